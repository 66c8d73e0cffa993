"""``smi-console bench train``: seconds per epoch of the paper-size model.

Ours: the project's trainer step (AdaTerm, bf16 autocast where the CPU has bf16 units,
truncated BPTT in 100-step chunks, eq. 6 loss). Baseline: a plain fp32 PyTorch loop with
Adam over the same model, data and chunking. Also ours in fp32, to separate the gain of
the precision from the rest. Synthetic data: 830 trajectories × 375 steps × 301
(the paper's training split), batch 128. Variants alternate epoch by epoch.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

TARGET_S_PER_EPOCH = 3.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--trajectories", type=int, default=830, help="training trajectories")
    parser.add_argument("--steps", type=int, default=375, help="steps per trajectory")
    parser.add_argument("--epochs", type=int, default=2, help="timed epochs per variant")
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")


def _baseline_batch(model, opt, x, y, *, chunk: int, gamma: float) -> None:
    """The plain loop: fp32, Adam, the same TBPTT and loss written directly."""
    import torch
    import torch.nn.functional as F

    state = None
    steps = x.shape[1]
    for s in range(0, steps, chunk):
        e = min(s + chunk, steps)
        xn = (x - model.input_mean) / model.input_std
        feats, state = model.lstm(model.encoder(xn[:, s:e]), state)
        logits = model.classifier(feats)
        loss = F.cross_entropy(logits.flatten(0, 1), y.repeat_interleave(e - s), reduction="sum")
        mean, raw = model.predictor(feats[:, : max(min(e, steps - 1) - s, 0)]).chunk(2, -1)
        scale = F.softplus(raw) + 1e-3
        target = xn[:, s + 1 : s + 1 + mean.shape[1]]
        nll = 0.5 * ((target - mean) / scale) ** 2 + torch.log(scale) + 0.5 * math.log(2 * math.pi)
        loss = (loss + gamma * nll.sum()) / x.shape[0]
        opt.zero_grad()
        loss.backward()
        opt.step()
        state = (state[0].detach(), state[1].detach())


def run(args: argparse.Namespace) -> dict:
    import torch

    from smi_console.classifier.adaterm import AdaTerm
    from smi_console.classifier.model import ContactLSTM
    from smi_console.classifier.synthetic import synthetic_dataset
    from smi_console.classifier.train import resolve_precision, train_batch

    torch.set_num_threads(int(args.threads))
    n, steps = (64, 30) if args.quick else (int(args.trajectories), int(args.steps))
    epochs = 1 if args.quick else int(args.epochs)
    batch, chunk, gamma = 128, 100, 0.02
    data = synthetic_dataset(n, steps, seed=0)
    y_all = torch.from_numpy(data.y)
    auto = resolve_precision("auto", torch.device("cpu"))

    def fresh(opt_name: str):
        torch.manual_seed(0)
        model = ContactLSTM()
        opt = (
            torch.optim.Adam(model.parameters(), lr=5e-4)
            if opt_name == "adam"
            else AdaTerm(model.parameters(), lr=5e-4)
        )
        return model, opt

    variants = {
        "ours": (auto, "adaterm"),
        "ours_fp32": ("fp32", "adaterm"),
        "baseline_fp32_adam": (None, "adam"),
    }
    setups = {k: fresh(opt) for k, (_, opt) in variants.items()}
    epoch_times: dict[str, list[float]] = {k: [] for k in variants}
    chunk_times: dict[str, list[float]] = {k: [] for k in variants}
    lengths = torch.full((batch,), steps)
    for ep in range(epochs + 1):  # epoch 0 warms up (allocator, oneDNN primitives)
        for name, (prec, _) in variants.items():
            model, opt = setups[name]
            order = np.random.default_rng([0, ep]).permutation(n)
            t_ep = time.perf_counter()
            for i in range(0, n, batch):
                idx = np.sort(order[i : i + batch])
                xb = torch.from_numpy(data.x[idx])
                yb = y_all[idx]
                t0 = time.perf_counter()
                if prec is None:
                    _baseline_batch(model, opt, xb, yb, chunk=chunk, gamma=gamma)
                else:
                    train_batch(
                        model,
                        opt,
                        xb,
                        yb,
                        lengths[: len(idx)],
                        chunk=chunk,
                        gamma=gamma,
                        precision=prec,
                    )
                if len(idx) == min(batch, n):  # full batches only
                    chunk_times[name].append((time.perf_counter() - t0) / math.ceil(steps / chunk))
            if ep > 0:
                epoch_times[name].append(time.perf_counter() - t_ep)
    updates = math.ceil(n / batch) * math.ceil(steps / chunk)
    res: dict[str, dict[str, float | str]] = {}
    for name, (prec, opt) in variants.items():
        sec = float(np.median(epoch_times[name]))
        res[name] = {
            "precision": prec or "fp32",
            "optimizer": opt,
            "seconds_per_epoch": sec,
            "seconds_per_chunk": float(np.median(chunk_times[name])),
            "updates_per_s": updates / sec,
            "frames_per_s": n * steps / sec,
        }
    base = float(res["baseline_fp32_adam"]["seconds_per_epoch"])
    ours = float(res["ours"]["seconds_per_epoch"])
    return {
        "trajectories": n,
        "steps": steps,
        "batch": batch,
        "chunk": chunk,
        "threads": int(args.threads),
        "timed_epochs": epochs,
        **res,
        "speedup_vs_baseline": base / ours,
        "speedup_bf16_vs_fp32": float(res["ours_fp32"]["seconds_per_epoch"]) / ours,
        "target_s_per_epoch": TARGET_S_PER_EPOCH,
        "meets_target": bool(ours <= TARGET_S_PER_EPOCH and base / ours >= 2.0),
        "load_average_1min": os.getloadavg()[0],
    }
