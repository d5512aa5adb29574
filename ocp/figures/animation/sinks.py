"""Writers of the frames, atomic: a GIF (Pillow) or an MP4 (ffmpeg through a pipe).

Frames go to a hidden temporary file in the target directory, renamed into place only when
complete; a failure or an interrupt leaves no file.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np


def find_ffmpeg() -> str | None:
    """Path of the ``ffmpeg`` executable on the PATH, or None when it is not installed."""
    return shutil.which("ffmpeg")


def _temp_beside(target: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # the mode of an ordinary new file, not mkstemp's 0600
    return Path(tmp)


class _GifSink:
    def __init__(self, target: Path, fps: float):
        self.target, self.frames = target, []
        self.delay_ms = 10 * max(2, int(round(100.0 / fps)))  # GIF delays: whole centiseconds

    def add(self, rgb: np.ndarray) -> None:
        from PIL import Image
        img = Image.fromarray(rgb, "RGB")
        self.frames.append(img.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                        dither=Image.Dither.NONE))

    def finish(self) -> None:
        tmp = _temp_beside(self.target)
        try:
            self.frames[0].save(tmp, format="GIF", save_all=True, append_images=self.frames[1:],
                                duration=self.delay_ms, loop=0, optimize=False)
            os.replace(tmp, self.target)
        finally:
            tmp.unlink(missing_ok=True)
            self.frames = []

    def abort(self) -> None:
        self.frames = []


class _Mp4Sink:
    def __init__(self, target: Path, fps: float, size, ffmpeg: str):
        self.target, self.tmp = target, _temp_beside(target)
        w, h = size
        cmd = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-",
               "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart",
               "-f", "mp4", str(self.tmp)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def add(self, rgb: np.ndarray) -> None:
        try:
            self.proc.stdin.write(np.ascontiguousarray(rgb).tobytes())
        except BrokenPipeError:
            self._fail()

    def _fail(self):
        err = self.proc.communicate()[1] if self.proc.poll() is None else self.proc.stderr.read()
        self.tmp.unlink(missing_ok=True)
        tail = (err or b"").decode(errors="replace").strip().splitlines()[-3:]
        raise RuntimeError(f"ffmpeg failed writing {self.target} (exit status {self.proc.returncode}): "
                           + " | ".join(tail))

    def finish(self) -> None:
        try:
            self.proc.stdin.close()
        except BrokenPipeError:
            pass
        err = self.proc.stderr.read()
        rc = self.proc.wait()
        if rc != 0:
            self.tmp.unlink(missing_ok=True)
            tail = (err or b"").decode(errors="replace").strip().splitlines()[-3:]
            raise RuntimeError(f"ffmpeg failed writing {self.target} (exit status {rc}): " + " | ".join(tail))
        os.replace(self.tmp, self.target)

    def abort(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.tmp.unlink(missing_ok=True)

