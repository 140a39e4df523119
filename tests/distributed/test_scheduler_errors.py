"""``--scheduler ADDRESS`` of something that is not a Dask scheduler is bad input (one line), even
when its bytes make Dask's handshake fail in an unexpected way."""

from __future__ import annotations

import socket
import struct
import threading

import pytest

from roscert.distributed import run_chunks
from roscert.errors import InputError


def test_a_peer_sending_a_huge_frame_length_is_bad_input() -> None:
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    port = srv.getsockname()[1]

    def serve() -> None:
        conn, _ = srv.accept()
        with conn:
            # a frame "length" of 2^61 bytes: Dask asked numpy for 2 EiB (MemoryError escaped)
            conn.sendall(struct.pack("Q", 2**61))
            conn.recv(1)  # hold the connection until the client gives up

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        with pytest.raises(InputError, match="cannot connect to the Dask scheduler") as info:
            run_chunks(abs, [1, 2], scheduler=f"tcp://127.0.0.1:{port}")
        assert info.value.field == "--scheduler"
    finally:
        srv.close()


def test_too_many_local_workers_is_bad_input() -> None:
    from roscert.distributed._run import MAX_LOCAL_WORKERS

    with pytest.raises(InputError, match="workers") as info:
        run_chunks(abs, [1], workers=MAX_LOCAL_WORKERS + 1)
    assert f"1..{MAX_LOCAL_WORKERS}" in str(info.value)
