"""SHA-256 of the full engine state after a short relax + flow run, for six configurations
(CH 5pt/9pt with central2/central4, AC penalty and Lagrange, noflux and Dirichlet boxes), on 1
and 2 threads. Used to check that an optimisation leaves every bit unchanged: run it before and
after (and with RUSTDROPS_NO_AVX2=1 / RUSTDROPS_NO_ALONE=1) and diff the outputs.

    python benchmarks/state_hashes.py > before.txt
"""

from __future__ import annotations

import hashlib
from typing import Any

import rustdrops

CASES: dict[str, dict[str, Any]] = {
    "ch5c2": dict(),
    "ch9c4": dict(laplacian="9pt", advection="central4", dt=0.25),
    "acpen": dict(dynamics="allen-cahn"),
    "aclag": dict(dynamics="allen-cahn", area_constraint="lagrange", laplacian="9pt"),
    "noflux": dict(subdomain_bc="noflux", L=64, packing_fraction=0.5),
    "dirich": dict(subdomain_bc="dirichlet", L=64, packing_fraction=0.5, L_sub=40),
}


def main() -> None:
    for name, kw in CASES.items():
        res = []
        for th in (1, 2):
            s = rustdrops.Simulation(rustdrops.Config(t_relax=20, threads=th, Pe=4.0, **kw))
            s.relax()
            s.advance(30)
            res.append(hashlib.sha256(s.state_bytes()).hexdigest())
        print(name, res[0][:16], "same for 1 and 2 threads:", res[0] == res[1])


if __name__ == "__main__":
    main()
