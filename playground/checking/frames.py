"""The one channel results cross from untrusted code: length-prefixed frames on a pipe.

A frame is a 4-byte big-endian length, a JSON header of that length, and — when the header
declares ``dtype``, ``shape`` and ``nbytes`` — exactly that many raw bytes of a numeric array.
The reading side never trusts the writer: headers and arrays are size-capped, a dtype must be a
plain number type and ``shape`` must match ``nbytes``, and a malformed stream ends what is read
(the rest is drained, so the writer is never left blocked).
"""
from __future__ import annotations

import json
import re
import struct
import threading

try:
    from fcntl import F_SETPIPE_SZ, fcntl
except ImportError:                   # not Linux: pipes keep their size
    F_SETPIPE_SZ = None

MAX_HEADER = 1 << 20
MAX_ARRAY = 256 << 20             # bytes of one array (a 2^24-entry float64 table is 128 MiB)
MAX_TOTAL = 1 << 30               # bytes of everything one child may hand back
MAX_FRAMES = 20000
_DTYPE = re.compile(r"[<>|][fiub][1248]")
_FIELDS = {"start": ("key", "call"), "done": ("key",), "error": ("key", "message"),
           "fatal": ("message",), "finished": ()}


PIPE_BYTES = 1 << 20              # Linux's default cap for an unprivileged process (pipe-max-size)


class FrameError(ValueError):
    pass


def widen(fd: int) -> None:
    """Give the pipe ``fd`` a 1 MiB buffer instead of 64 KiB. The reader is a thread that must
    take the GIL back after every read, while the check's main thread imports, compiles and
    draws: 16 MB of Torrance–Sparrow tables crossed in 256 such turns, each one holding the
    student's child up, and in 16 now (a cold Torrance–Sparrow check 0.93× the time,
    ``playground bench --check-latency --against``; with nothing else running, 1 MiB or 64 KiB
    makes no difference). Where the size cannot be set, the pipe stays as it was."""
    if F_SETPIPE_SZ is not None:
        try:
            fcntl(fd, F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass


def write(stream, header: dict, payload=b"") -> None:
    data = json.dumps(header).encode()
    _write_all(stream, struct.pack(">I", len(data)) + data)
    if len(payload):
        _write_all(stream, payload)


def _write_all(stream, data) -> None:
    """Every byte of ``data``: an unbuffered pipe may take fewer than asked in one write."""
    view = memoryview(data).cast("B")
    while len(view):
        view = view[stream.write(view):]


def write_array(stream, header: dict, arr) -> None:
    import numpy as np
    a = np.asarray(arr, order="C")          # C order; a 0-d array stays 0-d
    # the array's own bytes, not a copy of them (tobytes): a 1001² table is 8 MB
    write(stream, dict(header, dtype=a.dtype.str, shape=list(a.shape), nbytes=int(a.nbytes)),
          a.reshape(-1).view(np.uint8) if a.size else b"")


def _into(stream, buf):
    """Fill the writable buffer ``buf`` from the (blocking) stream; None if it ends first."""
    view, got = memoryview(buf), 0
    while got < len(buf):
        n = stream.readinto(view[got:got + (1 << 20)])
        if not n:
            return None
        got += n
    return buf


def read(stream, max_array: int = MAX_ARRAY):
    """(header, array or None), or None at the end of the stream; FrameError if malformed."""
    raw = _into(stream, bytearray(4))
    if raw is None:
        return None
    (n,) = struct.unpack(">I", raw)
    if n > MAX_HEADER:
        raise FrameError(f"a header of {n} bytes")
    data = _into(stream, bytearray(n))
    if data is None:
        raise FrameError("the stream ended inside a header")
    try:
        header = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        raise FrameError("a header that is not JSON") from None
    if not isinstance(header, dict):
        raise FrameError("a header that is not an object")
    if "nbytes" not in header:
        return header, None
    nbytes, dtype, shape = header.get("nbytes"), header.get("dtype"), header.get("shape")
    if not (isinstance(nbytes, int) and 0 <= nbytes <= max_array and isinstance(dtype, str)
            and _DTYPE.fullmatch(dtype) and isinstance(shape, list)
            and all(isinstance(s, int) and 0 <= s for s in shape) and len(shape) <= 8):
        raise FrameError("an array frame with a bad size, dtype or shape")
    import numpy as np
    dt = np.dtype(dtype)
    if int(np.prod(shape, dtype=np.int64)) * dt.itemsize != nbytes:
        raise FrameError("an array frame whose shape does not match its size")
    # read in place, no copy of the bytes; np.empty, not bytearray: no page is touched before
    # its bytes arrive, however large the header says the array is
    payload = _into(stream, np.empty(nbytes, dtype=np.uint8))
    if payload is None:
        raise FrameError("the stream ended inside an array")
    return header, payload.view(dt).reshape(shape)


def _well_formed(header: dict) -> bool:
    event = header.get("event")
    return isinstance(event, str) and event in _FIELDS and \
        all(isinstance(header.get(k), str) for k in _FIELDS[event])


class Reader:
    """Reads a child's result frames in a thread of its own while the child runs."""

    def __init__(self, stream):
        self.stream, self.records, self.problem = stream, [], None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        total = 0
        try:
            while len(self.records) < MAX_FRAMES:
                f = read(self.stream, min(MAX_ARRAY, MAX_TOTAL - total))
                if f is None:
                    return
                header, arr = f
                if not _well_formed(header):
                    continue            # the student's code can write here too: skip, not trust
                total += 0 if arr is None else arr.nbytes
                self.records.append((header, arr))
            self.problem = "Your Python code handed back too many results."
        except FrameError as exc:
            self.problem = (f"The results of your Python code could not be read ({exc}): did "
                            "your code write to the checker's channel, or return an array "
                            f"over {MAX_ARRAY >> 20} MiB?")
        except OSError:
            return
        finally:
            _drain(self.stream)

    def finish(self) -> list:
        self.thread.join(timeout=5)
        return list(self.records)


class Tail:
    """Keeps the last ``chars`` characters of a stream (what the student's code printed),
    reading and dropping the rest, so no amount of output fills memory or blocks the writer."""

    def __init__(self, stream, chars: int):
        self.stream, self.chars, self.data, self.total = stream, chars, b"", 0
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        try:
            while chunk := self.stream.read(1 << 16):
                self.total += len(chunk)
                self.data = (self.data + chunk)[-4 * self.chars:]
        except OSError:
            pass
        finally:
            self.stream.close()

    def finish(self) -> str:
        self.thread.join(timeout=5)
        text = self.data.decode("utf-8", "replace")[-self.chars:]
        if self.total > len(self.data):
            text = f"[{self.total} bytes printed; the last {len(text)} characters]\n" + text
        return text


def _drain(stream) -> None:
    try:
        while stream.read(1 << 16):
            pass
    except OSError:
        pass
    finally:
        stream.close()
