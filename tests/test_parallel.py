"""The generic parallel layer: order-preserving batched map over any Executor."""

from __future__ import annotations

import functools
import os
import time

import pytest

from hexagait.infra.parallel import (
    DaskExecutor,
    InlineExecutor,
    auto_batch_count,
    batches,
    capacity,
    even_batches,
    make_executor,
    map_batches,
)


def square_all(batch: list[int]) -> list[tuple[int, int]]:
    """Top level, so a spawned worker can unpickle it: (x, x^2, pid) per item."""
    return [(x * x, os.getpid()) for x in batch]


def slow_first(delay: float, batch: list[int]) -> list[int]:
    if 0 in batch:  # the first batch finishes last
        time.sleep(delay)
    return [x + 1 for x in batch]


def fails_on_three(batch: list[int]) -> list[int]:
    if 3 in batch:
        raise ArithmeticError("three")
    return batch


def test_batches_and_auto_size():
    assert list(batches(list(range(7)), 3)) == [[0, 1, 2], [3, 4, 5], [6]]
    assert list(batches([], 3)) == []
    with pytest.raises(ValueError, match="^batch_size: "):
        list(batches([1], 0))
    assert [len(b) for b in even_batches(list(range(13)), 8)] == [2, 2, 2, 2, 2, 1, 1, 1]
    assert sum(even_batches(list(range(13)), 8), []) == list(range(13))
    assert list(even_batches(list(range(3)), 8)) == [[0], [1], [2]]
    assert list(even_batches([], 8)) == []
    assert auto_batch_count(200, 2) == 8 and auto_batch_count(5, 2) == 5
    assert auto_batch_count(0, 2) == 1


def test_inline_map_calls_back_per_batch_and_propagates_errors():
    seen = []
    out = map_batches(InlineExecutor(), square_all, list(range(10)), 4, seen.append)
    assert [r[0] for r in out] == [x * x for x in range(10)]
    assert sorted(seen) == [2, 4, 4]
    seen.clear()
    out = map_batches(InlineExecutor(), square_all, list(range(10)), None, seen.append)
    assert [r[0] for r in out] == [x * x for x in range(10)]
    assert sorted(seen) == [2, 2, 3, 3]  # one worker: four even batches
    with pytest.raises(ArithmeticError, match="three"):
        map_batches(InlineExecutor(), fails_on_three, list(range(6)), 2)
    assert capacity(InlineExecutor()) == 1


def test_process_pool_keeps_item_order_whatever_finishes_first():
    with make_executor("local", 2) as pool:
        assert capacity(pool) == 2
        out = map_batches(pool, functools.partial(slow_first, 0.5), list(range(9)), 2)
        assert out == [x + 1 for x in range(9)]
        res = map_batches(pool, square_all, list(range(8)), 1)
    assert [r[0] for r in res] == [x * x for x in range(8)]
    assert all(pid != os.getpid() for _, pid in res)  # ran in the workers


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"kind": "cloud"}, "^kind: "),
        ({"kind": "local", "workers": 0}, "^workers: "),
        ({"kind": "local", "scheduler": "tcp://127.0.0.1:1"}, "`kind` dask"),
        ({"kind": "dask"}, "`scheduler`"),
        ({"kind": "dask", "workers": 2, "scheduler": "tcp://127.0.0.1:1"}, "^workers: "),
    ],
)
def test_make_executor_refuses_bad_combinations(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        make_executor(**kwargs)


# -- a tls:// scheduler ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    """A self-signed certificate and its key (PEM files) for 127.0.0.1, by ``openssl``."""
    import shutil
    import subprocess

    if shutil.which("openssl") is None:
        pytest.skip("needs the openssl command")
    tmp_path = tmp_path_factory.mktemp("tls")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1"]
        + ["-subj", "/CN=127.0.0.1", "-keyout", str(key), "-out", str(cert)],
        check=True,
        capture_output=True,
    )
    return str(cert), str(key)


def test_tls_options_build_a_security_that_requires_encryption(certificate):
    pytest.importorskip("distributed")
    from hexagait.cli.base import Workers
    from hexagait.infra.parallel import Tls

    cert, key = certificate
    pool = Workers("dask", None, "tls://127.0.0.1:1", cert, cert, key)
    tls = pool.tls()
    assert tls == Tls(cert, cert, key)
    security = tls.security()
    assert security.require_encryption
    assert (security.tls_ca_file, security.tls_client_cert, security.tls_client_key) == (
        cert,
        cert,
        key,
    )
    assert Workers().tls() is None
    with pytest.raises(ValueError, match="`tls_ca_file` and `tls_cert` go together"):
        Workers("dask", None, "tls://127.0.0.1:1", None, None, key).tls()


@pytest.mark.parametrize(
    "scheduler,tls,needle",
    [
        ("tls://127.0.0.1:1", None, "^scheduler: a tls:// address needs"),
        ("tcp://127.0.0.1:1", ("ca", "cert", None), "go with a tls:// scheduler"),
    ],
)
def test_tls_goes_with_a_tls_scheduler_and_back(scheduler, tls, needle):
    pytest.importorskip("distributed")
    from hexagait.infra.parallel import Tls

    with pytest.raises(ValueError, match=needle):
        make_executor("dask", scheduler=scheduler, tls=None if tls is None else Tls(*tls))
    with pytest.raises(ValueError, match="go with `kind` dask"):
        make_executor("inline", tls=Tls("ca", "cert"))


def test_a_tls_cluster_runs_the_batches_and_refuses_a_client_without_certificates(certificate):
    pytest.importorskip("distributed")
    from distributed import LocalCluster
    from distributed.security import Security

    from hexagait.infra.parallel import Tls

    cert, key = certificate
    cluster_security = Security(
        tls_ca_file=cert,
        tls_scheduler_cert=cert,
        tls_scheduler_key=key,
        tls_worker_cert=cert,
        tls_worker_key=key,
        tls_client_cert=cert,
        tls_client_key=key,
        require_encryption=True,
    )
    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tls://",
        host="127.0.0.1",
        dashboard_address=None,
        security=cluster_security,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:")
        with make_executor("dask", scheduler=address, tls=Tls(cert, cert, key)) as ex:
            assert map_batches(ex, square_all, list(range(5)), 2) == [
                (x * x, os.getpid()) for x in range(5)
            ]
        with pytest.raises(ValueError, match="^scheduler: a tls:// address needs"):
            make_executor("dask", scheduler=address)
        plain = address.replace("tls://", "tcp://")  # no handshake: refused in 2 s
        with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
            DaskExecutor(plain, timeout=2.0)
