"""Atomic file writing (every result goes to a temporary file, then is renamed) and the
check of an output folder where it enters."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from drake_mmimit.errors import OutputPathError


def _umask() -> int:
    # The process umask can only be read by setting it; put it straight back.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_folder(path: str | Path, option: str) -> Path:
    """``path`` as a folder given by ``option`` (existing or not): refused in one line when it
    is an existing file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"{option}: {path} is an existing file (expected a folder)")
    return path


def check_output_dir(path: str | Path) -> Path:
    """Checks that the output folder ``path`` could be used, creating nothing: an existing
    writable folder, or a new one whose nearest existing parent is a writable folder. A
    one-line OutputPathError otherwise. Call it where the input enters; create the folder
    (:func:`ensure_output_dir`) only once the input is accepted."""
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise OutputPathError(f"--out: {path} is an existing file (expected a folder, new or existing)")
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputPathError(f"--out: the folder {path} is not writable")
        return path
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputPathError(f"--out: cannot create the folder {path} ({parent} is a file)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputPathError(f"--out: cannot create the folder {path} ({parent} is not writable)")
    return path


def new_folders(path: str | Path) -> list[Path]:
    """The folders that creating ``path`` would create, outermost first (none if it exists)."""
    path = Path(path).absolute()
    missing = []
    while not path.exists():
        missing.append(path)
        path = path.parent
    return missing[::-1]


@contextmanager
def removed_if_refused(path: str | Path, refused: type[BaseException]) -> Iterator[None]:
    """Runs the block; if it raises ``refused`` (the input was refused), removes the folders
    of ``path`` that did not exist before it, with whatever was written into them, so that a
    refused run leaves nothing behind."""
    created = new_folders(path)
    try:
        yield
    except refused:
        if created and created[0].exists():
            shutil.rmtree(created[0])
        raise


def ensure_output_dir(path: str | Path) -> Path:
    """The output folder ``path``, created if needed; a one-line OutputPathError when it is
    an existing file or cannot be created or written. Call it before any work is done."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"--out: {path} is an existing file (expected a folder, new or existing)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputPathError(f"--out: cannot create the folder {path} ({e.strerror or type(e).__name__})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputPathError(f"--out: the folder {path} is not writable")
    return path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed over ``path`` when the block
    ends without an exception (an interrupted write leaves the previous file intact), and
    given the usual mode of a new file (0666 less the umask, as ``open()`` gives), not
    mkstemp's private 0600."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f"{path.suffix}.tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomic(path: str | Path, write: Callable[[Any], None], mode: str = "w") -> Path:
    """Call ``write(f)`` on a temporary file beside ``path``, then rename it over ``path``."""
    with atomic_path(path) as tmp, open(tmp, mode) as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    return write_atomic(path, lambda f: f.write(text))


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    return write_atomic(path, lambda f: f.write(data), mode="wb")


def write_json_atomic(path: str | Path, obj: Any) -> Path:
    return write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_video_atomic(path: str | Path, frames, fps: float, crf: int = 10) -> Path:
    """Writes RGB frames (H, W, 3) uint8 as an H.264 MP4 (yuv420p, so browsers play it),
    with imageio-ffmpeg's bundled encoder, atomically.
    ``crf`` 10 (high quality): at 18, x264's losses moved the tracked hand by 3-4 px."""
    import imageio_ffmpeg  # a heavy import, needed only here

    frames = list(frames)
    if not frames:
        raise ValueError("frames: expected at least one frame")
    height, width = frames[0].shape[:2]
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (width, height),
            fps=fps,
            codec="libx264",
            pix_fmt_out="yuv420p",
            quality=None,
            output_params=["-crf", str(crf), "-f", "mp4"],
            macro_block_size=1,
        )
        writer.send(None)
        for frame in frames:
            writer.send(np.ascontiguousarray(frame[:, :, :3], dtype=np.uint8).tobytes())
        writer.close()
    return Path(path)
