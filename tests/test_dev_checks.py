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
    assert [name for name, _ in dev.CHECKS] == ["ruff", "mypy", "lock"]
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


def test_the_install_goes_through_the_lock(monkeypatch, tmp_path, capsys):
    """ensure_venv installs with the running Python's lock as pip constraints."""
    dev = load_dev()
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    for name in ("python", "collision-course"):
        (bin_ / name).write_text("")
    monkeypatch.setattr(dev, "BIN", bin_)
    monkeypatch.setattr(dev, "STAMP", tmp_path / "stamp")
    calls = []
    monkeypatch.setattr(dev.subprocess, "run", lambda cmd, **kw: calls.append(cmd))
    dev.ensure_venv(frozenset({"test"}))
    install = calls[-1]
    lock = dev.lock_path()
    assert lock.exists(), "no lock for this Python: run python3 tools/lock.py"
    assert install[install.index("-c") + 1] == str(lock) and install[-1].endswith("[test]")
    assert (tmp_path / "stamp").read_text() == dev._wanted_stamp(frozenset({"test"}))
    calls.clear()
    dev.ensure_venv(frozenset({"test"}))                  # nothing changed: nothing installed
    assert calls == []


def test_after_the_suite_the_numerics_run_again_at_numpy_baseline(monkeypatch, capsys):
    dev = load_dev()
    monkeypatch.setattr(dev, "CHECKS", [])
    monkeypatch.setattr(dev, "dispatched_simd", lambda: "X86_V3 X86_V4")
    calls = []

    class Done:
        returncode = 0

    def record(cmd, **kw):
        calls.append((cmd, kw["env"].get("NPY_DISABLE_CPU_FEATURES")))
        return Done()
    monkeypatch.setattr(dev.subprocess, "run", record)
    assert dev.run_checks({}, []) == 0
    assert [env for _, env in calls] == [None, "X86_V3 X86_V4"]
    assert calls[1][0][-len(dev.BASELINE_CPU_TESTS):] == dev.BASELINE_CPU_TESTS
