"""``smi-console serve`` assembly: folders created on first use, models registered."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smi_console.cli import build_parser
from smi_console.errors import UnknownNameError
from smi_console.server.bootstrap import (
    ServeOptions,
    build_console,
    prepare_registry,
    shipped_model_dir,
)
from smi_console.server.config import ServerConfig
from smi_console.server.idle import IdleLoop


def test_serve_parser_has_the_documented_options() -> None:
    args = build_parser().parse_args(
        ["serve", "--host", "0.0.0.0", "--port", "0", "--token", "t" * 20, "--data", "d"]
    )
    assert (args.host, args.port, args.token, args.data) == ("0.0.0.0", 0, "t" * 20, Path("d"))
    assert build_parser().parse_args(["serve"]).host == "127.0.0.1"


def test_retrain_threads_leave_two_cores_and_a_bad_count_is_refused(monkeypatch) -> None:
    import os

    from smi_console.errors import ConfigError

    for cores, threads in ((2, 1), (4, 2), (8, 4), (64, 4)):
        monkeypatch.setattr(os, "cpu_count", lambda c=cores: c)
        assert ServerConfig().retrain_threads() == threads
        assert ServerConfig(train_priority="nice").retrain_threads() == 1
    assert ServerConfig(train_threads=3).retrain_threads() == 3
    assert build_parser().parse_args(["serve", "--train-threads", "2"]).train_threads == 2
    with pytest.raises(ConfigError, match="train_threads"):
        ServerConfig(train_threads=0)


def test_console_without_simulation_creates_its_folders(tmp_path: Path) -> None:
    cfg = ServerConfig(port=0, viser=False, data_dir=tmp_path / "d", models_dir=tmp_path / "m")
    con = build_console(ServeOptions(config=cfg, simulate=False))
    try:
        assert isinstance(con.state.loop, IdleLoop)
        assert (tmp_path / "d").is_dir() and (tmp_path / "m" / "registry.json").is_file()
        assert any("Simulation disabled" in b for b in con.state.banners)
        assert con.state.token is None
    finally:
        con.stop()


def test_a_given_model_folder_is_registered_and_activated(tmp_path: Path) -> None:
    src = tmp_path / "given"
    src.mkdir()
    shipped = shipped_model_dir()
    assert shipped is not None
    for name in ("model.json", "model.safetensors"):  # a real model: serve checks it
        (src / name).write_bytes((shipped / name).read_bytes())
    doc = json.loads((src / "model.json").read_text())
    doc["metrics"] = {"acc": 0.9}
    (src / "model.json").write_text(json.dumps(doc))
    reg = prepare_registry(tmp_path / "models", str(src))
    act = reg.active()
    assert act is not None and act.metrics["acc"] == 0.9
    assert Path(act.path) != src and (Path(act.path) / "model.json").is_file()
    assert prepare_registry(tmp_path / "models", act.version).active() == act
    with pytest.raises(UnknownNameError, match="v0001"):
        prepare_registry(tmp_path / "models", "v0042")


def test_non_loopback_console_generates_a_token_and_puts_it_in_the_url(tmp_path: Path) -> None:
    cfg = ServerConfig(
        host="0.0.0.0", port=0, viser=False, data_dir=tmp_path / "d", models_dir=tmp_path / "m"
    )
    con = build_console(ServeOptions(config=cfg, simulate=False))
    try:
        con.port = 1234  # not started: the URL logic only
        assert con.state.token and con.url.endswith(f"?token={con.state.token}")
    finally:
        con.stop()


def test_checkpoint_metrics_are_normalised_for_the_page() -> None:
    from smi_console.classes import CLASS_SLUGS
    from smi_console.server.registry import normalize_metrics

    m = normalize_metrics(
        {"val_acc": 0.8, "validation": {"acc": 0.75, "per_class_acc": {"push": 0.5}}}
    )
    assert m["acc"] == 0.75
    assert len(m["per_class"]) == 17 and m["per_class"][CLASS_SLUGS.index("push")] == 0.5
    assert normalize_metrics({"val_acc": 0.8})["acc"] == 0.8
