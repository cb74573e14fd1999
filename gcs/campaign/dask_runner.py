"""Running a campaign's flights on Dask distributed: a LocalCluster here, or an existing cluster.

Each flight is one Dask task (:func:`gcs.campaign.flight.run_flight`) that
keeps one core busy with its ``sitl`` for the whole flight, so workers get
one thread each and a LocalCluster one worker process per core. Dask does
the scheduling, the retries and the bookkeeping of lost workers:

* a flight whose vehicle would not start raises, and is retried
  ``retries`` times (``Client.submit(..., retries=)``);
* a worker that dies (killed, out of memory, its machine gone) has its
  running flights rescheduled on the others by the scheduler, up to
  ``distributed.scheduler.allowed-failures`` times (the LocalCluster is given
  ``retries``), after which the flight is reported failed with KilledWorker;
* anything else a flight does is a result, never an exception
  (a failed flight never stops the campaign).

On a cluster (``--scheduler tcp://HOST:PORT``) the workers need the project
installed and the scenario files at the same paths, and ``--out`` should be
a folder every worker can write (a shared file system); each flight's result
comes back to the client whatever the file system.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence

from gcs.campaign.matrix import FlightSpec


class EngineError(RuntimeError):
    """The cluster could not be started or reached (the message says which)."""


def _client(workers: int | None, scheduler: str | None, retries: int, connect_timeout_s: float):
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout=connect_timeout_s), None
        except (OSError, TimeoutError) as e:
            raise EngineError(f"--scheduler {scheduler}: no Dask scheduler answered "
                              f"within {connect_timeout_s:g} s ({e})") from None
    n = workers or os.cpu_count() or 1
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, scheduler_port=0, silence_logs=40)
    return Client(cluster), cluster


def run_flights(flights: Sequence[FlightSpec], out_dir: str, *, workers: int | None = None,
                scheduler: str | None = None, retries: int = 2, progress: bool = True,
                on_result: Callable[[dict, int, int], None] | None = None,
                connect_timeout_s: float = 30.0, fleet: int = 1) -> tuple[list[dict], dict]:
    """Fly every flight; (results in flight order, engine facts: scheduler address, workers).

    ``fleet`` > 1: each flight is a fleet of that many vehicles and one ground station, still
    one task (:func:`gcs.campaign.fleet_flight.run_fleet_flight`)."""
    try:
        from dask.distributed import as_completed
        from dask.distributed import progress as dask_progress
    except ImportError as e:
        raise EngineError(f"Dask is not installed in this Python ({e}): `make` or "
                          "`pip install -e .` installs dask and distributed") from None

    from gcs.campaign.flight import run_flight

    client, cluster = _client(workers, scheduler, retries, connect_timeout_s)
    try:
        info = client.scheduler_info()
        engine = {"scheduler": scheduler or client.scheduler.address, "local": cluster is not None,
                  "workers": len(info.get("workers", {})),
                  "threads": sum(w.get("nthreads", 0) for w in info.get("workers", {}).values())}
        if engine["workers"] == 0:
            client.wait_for_workers(1, timeout=connect_timeout_s)
            engine["workers"] = len(client.scheduler_info().get("workers", {}))
        token = f"{os.getpid()}-{time.time_ns()}"
        if fleet > 1:
            from gcs.campaign.fleet_flight import run_fleet_flight

            futures = {client.submit(run_fleet_flight, f.to_dict(), out_dir, fleet, key=f"{f.name}-{token}",
                                     pure=False, retries=retries): f for f in flights}
        else:
            futures = {client.submit(run_flight, f.to_dict(), out_dir, key=f"{f.name}-{token}", pure=False,
                                     retries=retries): f for f in flights}
        if progress and sys.stderr.isatty():
            dask_progress(list(futures), notebook=False)  # dask's bar; returns when all are done
            print(file=sys.stderr)
        results: list[dict] = []
        for fut in as_completed(list(futures)):
            spec = futures[fut]
            try:
                res = fut.result()
            except Exception as e:  # a flight that could not run at all, after Dask's retries
                res = lost_flight(spec, f"{type(e).__name__}: {e}")
            results.append(res)
            if on_result is not None:
                on_result(res, len(results), len(futures))
        return sorted(results, key=lambda r: r["flight"]), engine
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def lost_flight(spec: FlightSpec, reason: str) -> dict:
    """The result of a flight that never produced one (its worker died, its vehicle never started)."""
    return {"flight": spec.index, "seed": spec.seed, "scenario": spec.scenario, "fault": spec.fault.to_dict(),
            "fault_text": spec.fault.describe(), "wind_mps": spec.wind_mps,
            "wind_from_deg": spec.wind_from_deg, "verdict": "failed", "reason": reason,
            "parcels_planned": None, "parcels_delivered": None, "collisions": None,
            "landed_at_truck": False, "failsafes": []}
