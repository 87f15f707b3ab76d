"""The one channel a student's results cross: frames on a pipe, written whole, read in place,
and a malformed stream refused with a FrameError, never trusted."""
import io
import json
import os
import struct
import threading

import numpy as np
import pytest

from playground.checking import frames


class Trickle(io.RawIOBase):
    """A writer that takes at most ``most`` bytes a call, as a pipe may."""

    def __init__(self, most=1000):
        self.most, self.data = most, bytearray()

    def writable(self):
        return True

    def write(self, b):
        b = memoryview(b).cast("B")[:self.most]
        self.data += b
        return len(b)


ARRAYS = [np.arange(6, dtype=np.float64).reshape(2, 3), np.array(3.5), np.zeros((0, 4)),
          np.array([True, False]), np.arange(-5, 5, dtype=np.int32)[::2],
          np.random.default_rng(0).random((1001, 1001))]


def test_arrays_come_back_as_they_were_through_a_pipe_and_short_writes():
    r, w = os.pipe()

    def send():
        with os.fdopen(w, "wb", buffering=0) as out:
            for i, a in enumerate(ARRAYS):
                frames.write_array(out, {"event": "done", "key": str(i)}, a)
            frames.write(out, {"event": "finished"})
    t = threading.Thread(target=send)
    t.start()
    with os.fdopen(r, "rb", buffering=0) as inp:
        got = [frames.read(inp) for _ in range(len(ARRAYS) + 1)]
        assert frames.read(inp) is None
    t.join()
    for (header, arr), a in zip(got, ARRAYS):
        assert arr.dtype == a.dtype and arr.shape == a.shape and np.array_equal(arr, a)
        assert arr.flags.writeable
    assert got[-1] == ({"event": "finished"}, None)
    slow = Trickle(777)
    frames.write_array(slow, {"event": "done", "key": "big"}, ARRAYS[-1])
    header, arr = frames.read(io.BytesIO(bytes(slow.data)))
    assert header["key"] == "big" and np.array_equal(arr, ARRAYS[-1])


def _frame(header: dict, payload: bytes = b"") -> bytes:
    data = json.dumps(header).encode()
    return struct.pack(">I", len(data)) + data + payload


@pytest.mark.parametrize("stream, why", [
    (struct.pack(">I", frames.MAX_HEADER + 1), "header of"),
    (struct.pack(">I", 10) + b"{}", "inside a header"),
    (_frame({"event": "done", "dtype": "<f8", "shape": [2], "nbytes": 16}, b"\0" * 8),
     "inside an array"),
    (_frame({"event": "done", "dtype": "<f8", "shape": [3], "nbytes": 16}), "does not match"),
    (_frame({"event": "done", "dtype": "|O8", "shape": [2], "nbytes": 16}), "bad size"),
    (_frame({"event": "done", "dtype": "<f8", "shape": [1 << 40], "nbytes": 1 << 43}),
     "bad size"),
    (struct.pack(">I", 4) + b"[1] ", "not an object"),
])
def test_a_malformed_stream_is_refused(stream, why):
    with pytest.raises(frames.FrameError, match=why):
        frames.read(io.BytesIO(stream))


def test_the_reader_skips_what_is_not_a_result_and_drains_the_rest():
    r, w = os.pipe()
    reader = frames.Reader(os.fdopen(r, "rb", buffering=0))
    with os.fdopen(w, "wb", buffering=0) as out:
        frames.write(out, {"event": "start", "key": 3})             # key not a string: skipped
        frames.write(out, {"event": "surprise"})                    # no such event: skipped
        frames.write_array(out, {"event": "done", "key": "t"}, np.ones(3))
        out.write(struct.pack(">I", 5) + b"nope!" + b"\0" * 100000)  # then garbage
    records = reader.finish()
    assert [h["key"] for h, _ in records] == ["t"] and np.array_equal(records[0][1], np.ones(3))
    assert "could not be read" in reader.problem


@pytest.mark.skipif(frames.F_SETPIPE_SZ is None, reason="pipe sizes are set on Linux only")
def test_a_widened_pipe_holds_a_mebibyte_and_the_childs_results_pipe_is_one(monkeypatch, tmp_path):
    import fcntl
    r, w = os.pipe()
    try:
        assert fcntl.fcntl(w, fcntl.F_GETPIPE_SZ) < frames.PIPE_BYTES       # Linux's 64 KiB
        frames.widen(w)
        assert fcntl.fcntl(r, fcntl.F_GETPIPE_SZ) == frames.PIPE_BYTES      # the pipe's, both ends
    finally:
        os.close(r), os.close(w)
    with open(tmp_path / "file", "wb") as f:
        frames.widen(f.fileno())         # not a pipe: left as it is, no error
    from playground.checking import lessons, sandbox
    widened = []
    monkeypatch.setattr(frames, "widen", lambda fd: widened.append(fcntl.fcntl(fd, fcntl.F_GETPIPE_SZ)))
    lesson = lessons.get("phong-table")
    run = sandbox.start_for(lesson, lesson.solution_dir, sandboxed=False).wait()
    assert run.fatal is None and run.outputs and len(widened) == 1
