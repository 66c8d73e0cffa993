import argparse

from smi_console.bench import inference, train


def _args(**kw) -> argparse.Namespace:
    return argparse.Namespace(quick=True, json=True, **kw)


def test_inference_benchmark_reports_ours_beside_eager_nn_lstm_and_agrees_with_it():
    res = inference.run(_args(model=None, ticks=400, rounds=2))
    assert res["model_parameters"] == 681_523
    for name in ("ours_numpy", "ours_onnxruntime", "baseline_nn_lstm"):
        assert 0 < res[name]["p50_ms"] <= res[name]["p99_ms"]
    assert res["max_abs_diff_vs_torch"] < 1e-5


def test_train_benchmark_quick_run_reports_all_three_variants():
    res = train.run(_args(trajectories=830, steps=375, epochs=2, threads=1))
    for name in ("ours", "ours_fp32", "baseline_fp32_adam"):
        assert res[name]["seconds_per_epoch"] > 0 and res[name]["updates_per_s"] > 0
    assert res["ours"]["precision"] in ("bf16", "fp32")
