"""`collision-course compare` end to end on a small scenario."""
from __future__ import annotations

import json

from PIL import Image

from conftest import SCENARIOS, scenario_dict, write_yaml


def test_compare_end_to_end(tmp_path, cli):
    noisy = write_yaml(tmp_path, scenario_dict(sensing={"position_noise": 0.02},
                                               world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 8}))
    out = tmp_path / "cmp"
    code, stdout, _ = cli("compare", SCENARIOS / "head_on.yaml", noisy, "--policies", "none,priority_orca,priority",
                          "--seeds", 2, "--out", out, "--quiet")
    assert code == 0 and "compare.md" in stdout
    data = json.loads((out / "compare.json").read_text())
    assert len(data["runs"]) == 2 * 3 * 2
    head_on = data["summary"]["head_on"]
    assert list(head_on) == ["none", "priority_orca", "priority"]
    assert head_on["none"]["robot_contacts"]["mean"] >= 1
    assert head_on["none"]["risk_ratio"]["mean"] == 1.0
    assert head_on["priority_orca"]["robot_contacts"]["mean"] == 0
    assert head_on["priority_orca"]["risk_ratio"]["mean"] == 0.0
    assert head_on["priority_orca"]["success"] == {"mean": 1.0, "lo": 1.0, "hi": 1.0, "n": 2}
    md = (out / "compare.md").read_text()
    assert "## head_on" in md and "## test" in md and "| priority_orca |" in md
    png = Image.open(out / "contacts_vs_extra_time.png")
    assert png.size[0] > 400 and sum(1 for c in png.convert("L").histogram() if c) > 10


def test_unknown_policy_is_a_user_error(tmp_path, cli):
    code, _, err = cli("compare", SCENARIOS / "head_on.yaml", "--policies", "none,prority", "--out", tmp_path / "o")
    assert code == 2 and "did you mean 'priority'" in err


