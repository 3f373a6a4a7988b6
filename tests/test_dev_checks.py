"""tools/dev.py test: ruff and mypy run before pytest, and the first failure stops the job."""
import importlib.util
import os

from conftest import ROOT


def load_dev():
    spec = importlib.util.spec_from_file_location("dev_tool", ROOT / "tools" / "dev.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_lint_and_types_come_first_and_stop_the_job(monkeypatch, capsys):
    dev = load_dev()
    assert [name for name, _ in dev.CHECKS] == ["ruff", "mypy"]
    ran = []
    monkeypatch.setattr(dev, "CHECKS", [("first", ["-c", "print('first ran')"]),
                                        ("broken", ["-c", "import sys; sys.exit(3)"]),
                                        ("never", ["-c", "print('never ran')"])])
    real_run = dev.subprocess.run

    def spy(cmd, **kw):
        ran.append(cmd)
        return real_run(cmd, **kw)

    monkeypatch.setattr(dev.subprocess, "run", spy)
    assert dev.run_checks(dict(os.environ), ["-q"]) == 3
    out = capsys.readouterr().out
    assert "dev: broken failed (exit 3)" in out and "dev: pytest" not in out
    assert len(ran) == 2                                   # never, and pytest, did not start
