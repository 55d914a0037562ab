"""Cost and effect of the health-check / recentring interval (check_every) on the dense default
scene: relax 1000, then 2048 time units from the same state at check_every = 1, 2, 4, 8, 16 (1
thread). Output: benchmarks/results/check_every.txt."""
import time, numpy as np, rustdrops
base = rustdrops.Config(t_relax=1000, threads=1)
sim = rustdrops.Simulation(base); sim.relax()
state = sim.state_bytes()
res = {}
for ce in (1, 2, 4, 8, 16):
    s = rustdrops.Simulation(base.replace(check_every=ce)); s.load_fields(state)
    x0 = s.observe().column("x").to_numpy(); y0 = s.observe().column("y").to_numpy()
    t0 = time.perf_counter(); s.advance(2048); wall = time.perf_counter() - t0
    o = s.observe(); dx = o.column("x").to_numpy() - x0; dy = o.column("y").to_numpy() - y0
    area = np.array([np.sum(s.box_field(i)[0]**2)/4 for i in range(s.n)])
    res[ce] = (dx, dy, area, wall)
r = res[1]
for ce, (dx, dy, a, wall) in res.items():
    print(f"check_every={ce:3d} wall {wall:.3f}s  <V_par> rel diff {abs(dx.mean()-r[0].mean())/abs(r[0].mean()):.2e}  "
          f"traj rms diff {np.sqrt(np.mean((dx-r[0])**2+(dy-r[1])**2)):.2e} sites  area rms rel diff {np.sqrt(np.mean(((a-r[2])/r[2])**2)):.2e}")
