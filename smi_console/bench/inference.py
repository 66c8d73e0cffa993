"""``smi-console bench inference``: streaming latency per 100 Hz tick, both patches.

Ours: :class:`StreamingClassifier` (hand-written numpy step, input validation on).
Also ours with ``engine="onnxruntime"`` (the exported step, validation on).
Baseline: the same model in eager PyTorch, ``nn.LSTM`` stepped one frame at a time
(``no_grad``, batch 2, state carried). The
engines alternate in rounds so that they see the same machine load.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

TARGET_P99_MS = 0.15


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model", default=None, help="model directory (default: random paper-size model)"
    )
    parser.add_argument("--ticks", type=int, default=5000, help="timed ticks per engine")
    parser.add_argument("--rounds", type=int, default=10, help="alternating rounds")


def _stats(ts: list[float]) -> dict[str, float]:
    a = np.asarray(ts) * 1e3
    return {
        "p50_ms": float(np.median(a)),
        "p99_ms": float(np.percentile(a, 99)),
        "mean_ms": float(a.mean()),
    }


def _paper_model():
    import torch

    from smi_console.classes import CLASS_SLUGS
    from smi_console.classifier.checkpoint import ModelInfo
    from smi_console.classifier.model import ContactLSTM

    torch.manual_seed(0)
    model = ContactLSTM().eval()
    mean = np.full(301, 0.2, np.float32)
    std = np.full(301, 0.15, np.float32)
    model.set_normalization(torch.from_numpy(mean), torch.from_numpy(std))
    info = ModelInfo(
        config=model.config,
        classes=CLASS_SLUGS,
        columns=tuple(range(301)),
        modalities=("force", "proximity", "acceleration"),
        mean=mean,
        std=std,
    )
    return model, info


def run(args: argparse.Namespace) -> dict:
    import torch

    from smi_console.classifier.checkpoint import load_model
    from smi_console.classifier.model import count_parameters
    from smi_console.classifier.stream import StreamingClassifier

    torch.set_num_threads(1)  # one tick is latency-bound; a second thread only adds sync
    ticks = 400 if args.quick else int(args.ticks)
    rounds = 2 if args.quick else int(args.rounds)
    per_round = max(ticks // rounds, 1)
    model, info = load_model(args.model) if args.model else _paper_model()
    model.eval()
    stream = StreamingClassifier(model, info)
    rng = np.random.default_rng(0)
    frames = rng.random((per_round + 50, 2, info.frame_width)).astype(np.float32)
    cols = torch.as_tensor(np.asarray(info.columns))
    stream_ort = StreamingClassifier(model, info, engine="onnxruntime")
    state = {"torch": None}

    def torch_tick(f: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            x = torch.from_numpy(f)[:, None, :].index_select(2, cols)
            out = model(x, state["torch"], predict=False)
            state["torch"] = out.state
            return torch.softmax(out.logits[:, 0], -1).numpy()

    engines = {
        "ours_numpy": stream.step,
        "ours_onnxruntime": stream_ort.step,
        "baseline_nn_lstm": torch_tick,
    }
    times: dict[str, list[float]] = {k: [] for k in engines}
    worst = 0.0
    for r in range(rounds):
        for name, tick in engines.items():
            if r == 0:
                for f in frames[:50]:  # warm-up (and the equality check below)
                    tick(f)
            for f in frames[50 : 50 + per_round]:
                t0 = time.perf_counter()
                tick(f)
                times[name].append(time.perf_counter() - t0)
        worst = max(worst, float(np.abs(stream.step(frames[0]) - torch_tick(frames[0])).max()))
    res = {k: _stats(v) for k, v in times.items()}
    ours, base = res["ours_numpy"], res["baseline_nn_lstm"]
    return {
        "model_parameters": count_parameters(model),
        "ticks_per_engine": len(times["ours_numpy"]),
        **res,
        "speedup_p50": base["p50_ms"] / ours["p50_ms"],
        "speedup_p99": base["p99_ms"] / ours["p99_ms"],
        "target_p99_ms": TARGET_P99_MS,
        "meets_target": bool(ours["p99_ms"] <= TARGET_P99_MS),
        "meets_target_onnxruntime": bool(res["ours_onnxruntime"]["p99_ms"] <= TARGET_P99_MS),
        "max_abs_diff_vs_torch": worst,
        "load_average_1min": os.getloadavg()[0],
    }
