"""Shared helpers of the Python package's tests: the workspace's own Rust programs as the README's
test command (`cargo test --workspace`) builds them."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def target_dir() -> pathlib.Path:
    """The workspace's cargo target directory (`CARGO_TARGET_DIR` when set)."""
    env = os.environ.get("CARGO_TARGET_DIR")
    return pathlib.Path(env) if env else ROOT / "target"


def cargo_executable(kind: str, name: str) -> pathlib.Path:
    """The executable of the workspace's `--bin NAME` or `--example NAME` as `cargo test --workspace`
    builds it (in target/debug); built by that command when it is not there yet."""
    sub = {"bin": "", "example": "examples"}[kind]
    path = target_dir() / "debug" / sub / name
    if not path.is_file():
        subprocess.run(["cargo", "test", "--workspace", "--no-run", "--quiet"], cwd=ROOT, check=True)
    if not path.is_file():
        raise RuntimeError(f"`cargo test --workspace --no-run` built no {path}")
    return path


@pytest.fixture(scope="session")
def lsms_cli() -> pathlib.Path:
    """The `lsms` command-line program of the workspace."""
    return cargo_executable("bin", "lsms")


@pytest.fixture(scope="session")
def custom_controller() -> pathlib.Path:
    """The Rust example `examples/custom_controller.rs`."""
    return cargo_executable("example", "custom_controller")
