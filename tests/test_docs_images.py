"""tools/make_docs_images.py: a real command-line tool (help, bad input), writing only under --out."""
import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parent.parent / "tools" / "make_docs_images.py"


def run(*args, cwd=None):
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_help_and_bad_jobs(tmp_path):
    p = run("--help")
    assert p.returncode == 0 and "--out" in p.stdout and "gallery" in p.stdout
    p = run("--jobs", "demo,pictures", "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and "pictures" in p.stderr and not (tmp_path / "x").exists()


def test_demo_job_writes_only_the_gif_under_out(tmp_path):
    p = run("--jobs", "demo", "--out", str(tmp_path / "d"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert sorted(q.name for q in (tmp_path / "d").iterdir()) == ["demo.gif"]
    assert sorted(q.name for q in tmp_path.iterdir()) == ["d"]          # nothing else, no run folders
    assert "contacts" in p.stdout
