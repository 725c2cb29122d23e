"""D11 (issue 19): ``bench --make-reference --scheduler ADDRESS`` accepts only tcp://HOST:PORT,
refuses anything else in one line (exit 2) without repeating the address (it can hold a
password), and says so when the scheduler cannot be reached or has no worker."""

import re

import pytest

import forcedist.bench.reference as reference
import forcedist.cli.bench as cli_bench
from forcedist.cli import main
from forcedist.errors import UsageError
from forcedist.models import get_model
from forcedist.sampling import random_requests

SECRET = "pw-7d1f"
BAD = [
    f"tcp://user:{SECRET}@127.0.0.1:1",
    f"garbage{SECRET}",
    f"inproc://{SECRET}",
    f"ucx://{SECRET}:8786",
    f"tls://{SECRET}:8786",
    f"tcp://[::1{SECRET}",
    f"http://{SECRET}:8786",
    f"/tmp/{SECRET}.sock",
    f"tcp://{SECRET}",
    f"tcp://{SECRET}:99999",
    f"tcp://{SECRET}:8786/path",
    f"tcp://{SECRET}:x",
]


@pytest.mark.parametrize("address", BAD)
def test_bad_address_is_refused_without_echo(address, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli_bench, "REFERENCE_DIR", tmp_path)
    args = ["bench", "--make-reference", "--suite", "random", "--n", "2", "--no-progress"]
    assert main([*args, "--scheduler", address]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("forcedist bench: error: --scheduler:"), lines
    assert SECRET not in captured.err + captured.out
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "tcp://[::1]:8786", "tcp://h.x:1"])
def test_good_address_is_kept(address):
    assert reference.check_scheduler(address) == address


def _requests():
    model = get_model("awiwi-index")
    return model, random_requests(model, 2, seed=1)


def test_unreachable_scheduler_is_one_message(monkeypatch):
    """(Already so before issue 19; kept beside the new checks.)"""
    monkeypatch.setattr(reference, "CONNECT_TIMEOUT_S", 1)
    model, requests = _requests()
    with pytest.raises(UsageError, match=re.escape("cannot reach the Dask scheduler at tcp://")):
        reference.compute_optima(model, requests, "tcp://127.0.0.1:1")


def test_a_scheduler_without_workers_is_not_waited_on_forever(monkeypatch):
    from dask.distributed import LocalCluster

    monkeypatch.setattr(reference, "WORKER_WAIT_S", 1)
    model, requests = _requests()
    with (
        LocalCluster(
            n_workers=0, processes=False, protocol="tcp://", dashboard_address=":0"
        ) as cluster,
        pytest.raises(UsageError, match="has no worker after 1 s"),
    ):
        reference.compute_optima(model, requests, cluster.scheduler_address)
