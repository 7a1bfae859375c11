"""How the frames in this folder were made from their sources (README.md): run with the
two repositories' git directories, e.g.

    python tests/data/real/convert.py ARC_GIT_DIR PCL_GIT_DIR

PNG files are decoded and written again with PNG compression 9 (lossless: the pixels are
the source's); the PCL point cloud (binary_compressed PCD, LZF) is decoded here and its z
written as a 16-bit depth PNG in millimetres with the colour beside it, and its
intrinsics fitted to the cloud (u = fx x / z + cx: exact to 2e-4 px).
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).parent
ARC_COMMIT = "33c02ba97097d7a3109736da47f7ded0fc8f19ff"
PCL_COMMIT = "1fdb03883eab28f642e938d9bf4d317903212cb4"
PNG = [cv2.IMWRITE_PNG_COMPRESSION, 9]


def _show(git_dir: str, commit: str, path: str) -> bytes:
    return subprocess.run(
        ["git", f"--git-dir={git_dir}", "show", f"{commit}:{path}"], check=True, capture_output=True
    ).stdout


def _decode(data: bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)


def _lzf(data: bytes, size: int) -> bytes:
    out, i = bytearray(), 0
    while i < len(data):
        ctrl = data[i]
        i += 1
        if ctrl < 32:
            out += data[i : i + ctrl + 1]
            i += ctrl + 1
            continue
        length, ref = ctrl >> 5, len(out) - ((ctrl & 0x1F) << 8) - 1
        if length == 7:
            length += data[i]
            i += 1
        ref -= data[i]
        i += 1
        for _ in range(length + 2):
            out.append(out[ref])
            ref += 1
    assert len(out) == size
    return bytes(out)


def _pcd(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(x, y, z) float32 (3, H, W) [m] and RGB uint8 (H, W, 3) of an organised x y z rgba PCD."""
    key = b"DATA binary_compressed\n"
    start = data.index(key) + len(key)
    header = data[:start].decode()
    width = int(header.split("WIDTH ")[1].split()[0])
    height = int(header.split("HEIGHT ")[1].split()[0])
    packed, size = struct.unpack("<II", data[start : start + 8])
    raw = _lzf(data[start + 8 : start + 8 + packed], size)
    n = width * height
    x, y, z = (np.frombuffer(raw, "<f4", n, 4 * n * k).reshape(height, width) for k in range(3))
    rgba = np.frombuffer(raw, "<u4", n, 12 * n).reshape(height, width)
    rgb = np.stack([(rgba >> 16) & 255, (rgba >> 8) & 255, rgba & 255], axis=-1).astype(np.uint8)
    return np.stack([x, y, z]), rgb


def _write_intrinsics(name: str, fx, fy, cx, cy, extra: dict) -> None:
    document = {"fx": fx, "fy": fy, "cx": cx, "cy": cy, "width": 640, "height": 480, **extra}
    (HERE / f"{name}.intrinsics.json").write_text(json.dumps(document, indent=1) + "\n")


def arc(git_dir: str) -> None:
    demo = "parallel-jaw-grasping/convnet/demo"
    frames = {
        "arc_tote_0": (
            f"{demo}/input-0",
            f"{demo}/background-0",
            f"{demo}/camera-0.intrinsics.txt",
        ),
        "arc_tote_1": (f"{demo}/input-1", None, f"{demo}/camera-1.intrinsics.txt"),
    }
    for name, (frame, background, intrinsics) in frames.items():
        for kind in ("color", "depth"):
            image = _decode(_show(git_dir, ARC_COMMIT, f"{frame}.{kind}.png"))
            cv2.imwrite(str(HERE / f"{name}.{kind}.png"), image, PNG)
        if background is not None:
            image = _decode(_show(git_dir, ARC_COMMIT, f"{background}.depth.png"))
            cv2.imwrite(str(HERE / f"{name}.background.depth.png"), image, PNG)
        K = np.loadtxt(_show(git_dir, ARC_COMMIT, intrinsics).decode().splitlines())
        _write_intrinsics(name, K[0, 0], K[1, 1], K[0, 2], K[1, 2], {"depth_scale": 1e-4})


def pcl(git_dir: str) -> None:
    (x, y, z), rgb = _pcd(_show(git_dir, PCL_COMMIT, "test/milk_cartoon_all_small_clorox.pcd"))
    ok = np.isfinite(z) & (z > 0)
    v, u = np.nonzero(ok)
    fx, cx = np.linalg.lstsq(np.column_stack([x[ok] / z[ok], np.ones(ok.sum())]), u, rcond=None)[0]
    fy, cy = np.linalg.lstsq(np.column_stack([y[ok] / z[ok], np.ones(ok.sum())]), v, rcond=None)[0]
    cv2.imwrite(str(HERE / "pcl_floor_bottles.color.png"), rgb[..., ::-1], PNG)
    depth_mm = np.where(ok, np.round(np.nan_to_num(z) * 1000), 0).astype(np.uint16)
    cv2.imwrite(str(HERE / "pcl_floor_bottles.depth.png"), depth_mm, PNG)
    _write_intrinsics(
        "pcl_floor_bottles", *(round(float(a), 3) for a in (fx, fy, cx, cy)), {"depth_scale": 1e-3}
    )
    stem = "test/grabber_sequences/tiff/frame_20121214T142255.814212"
    for kind, out in (("rgb", "color"), ("depth", "depth")):
        image = _decode(_show(git_dir, PCL_COMMIT, f"{stem}_{kind}.tiff"))
        cv2.imwrite(str(HERE / f"pcl_floor_laptop.{out}.png"), image, PNG)
    _write_intrinsics("pcl_floor_laptop", 525.0, 525.0, 320.0, 240.0, {"depth_scale": 1e-3})


if __name__ == "__main__":
    arc(sys.argv[1])
    pcl(sys.argv[2])
