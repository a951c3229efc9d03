"""Every experiment of the paper runs end to end on CPU with tiny policies and writes its files."""

import os

import numpy as np
import pytest

from hfplp_newton.evaluation.analysis import knn_accuracy, tsne
from hfplp_newton.evaluation.impact import swing_time
from hfplp_newton.tools.eval import SCENARIOS
from hfplp_newton.tools.eval import main as eval_main


def test_all_scenarios_write_csv_png_and_report(tiny_variants, tmp_path):
    argv = ["--device", "cpu", "--trials", "1", "--time-scale", "0.03", "--out", str(tmp_path)]
    for name, path in tiny_variants.items():
        argv += ["--policy", f"{name}={path}"]
    assert eval_main(argv) == 0
    files = os.listdir(tmp_path)
    for stem in ("joint_tracking", "disturbance_adaptation", "ablation_ate", "actuator_mismatch", "payload_sweep",
                 "impact", "tsne", "terrain_traversal"):
        assert f"{stem}.csv" in files, stem
        assert any(f.startswith(stem) and f.endswith(".png") for f in files), stem
    report = (tmp_path / "report.md").read_text()
    assert report.count("\n## ") == len(SCENARIOS) + 1  # metrics section + one per experiment
    for f in files:
        if f.endswith(".png"):
            assert f"]({f})" in report


def test_eval_rejects_unknown_variant_and_missing_checkpoint(capsys):
    assert eval_main(["--policy", "HFPLP-XL=x"]) == 2
    assert "unknown variant 'HFPLP-XL'" in capsys.readouterr().err
    assert eval_main(["--policy", "HFPLP-DAAC=no/such/run"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err


def test_tsne_separates_clusters():
    rng = np.random.default_rng(0)
    centres = rng.normal(size=(4, 12)) * 5.0
    x = np.concatenate([c + rng.normal(size=(40, 12)) for c in centres])
    labels = np.repeat(np.arange(4), 40)
    emb = tsne(x, perplexity=15.0, iterations=300)
    assert emb.shape == (160, 2)
    assert knn_accuracy(emb, labels) > 0.95
    assert knn_accuracy(rng.normal(size=(160, 2)), labels) < 0.5  # random points are not separable


def test_swing_time_matches_small_angle_limit():
    # a quarter period pi/2 sqrt(L/g) for small swings, longer for large ones
    assert swing_time(0.01) == pytest.approx(np.pi / 2 * np.sqrt(1.0 / 9.81), rel=1e-3)
    assert swing_time(np.radians(60)) > swing_time(0.01) * 1.05
