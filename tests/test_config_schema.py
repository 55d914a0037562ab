"""Config is generated from the engine's parameter schema (one definition of each key): frozen,
grouped, checked by the engine, round-tripping through TOML; checkpoints carry the parameters
field by field under a versioned header."""

from __future__ import annotations

import dataclasses
import math
import pickle

import pytest
import rustdrops
from rustdrops import CheckpointError, Config, ConfigError, Simulation, _rustdrops
from rustdrops.config import GROUPS, SCHEMA, group_keys


def small(**kw) -> Config:
    return Config(**{**dict(L=64, t_relax=50, t_sim=200, sample_every=10), **kw})


def test_fields_are_the_engine_schema() -> None:
    schema = _rustdrops.param_schema()
    names = [s["name"] for s in schema]
    assert len(names) == len(set(names))
    init_fields = [f.name for f in dataclasses.fields(Config) if f.init]
    assert init_fields == names  # nothing listed in Python: a key added in Rust shows up here
    assert list(SCHEMA) == names
    for s in schema:
        assert getattr(Config(), s["name"]) == s["default"], s["name"]
        assert s["group"] in GROUPS and s["doc"] and "\n" not in s["doc"]
    assert set(Config().engine_params()) == {s["name"] for s in schema if s["engine"]}
    assert set(Config().resolved) == set(names)
    # the choices are the engine's enum names
    assert SCHEMA["integrator"].choices == ("euler", "imex", "imex2", "etd1", "etdrk2")
    assert SCHEMA["dynamics"].choices == ("cahn-hilliard", "allen-cahn")
    assert "dynamics" in (Config.__doc__ or "")


def test_groups() -> None:
    assert group_keys("physics") == ("L", "Lx", "R", "xi", "eps", "M", "d", "Pe",
                                     "packing_fraction", "dynamics", "area_constraint", "mu_area",
                                     "flow", "eta", "friction", "mean_force")
    assert group_keys("numerics") == ("numerics", "dt", "L_sub", "subdomain_bc", "laplacian",
                                      "advection", "integrator", "flow_every", "target_error")
    assert group_keys("run_control") == ("t_relax", "t_sim", "sample_every", "seed", "centers",
                                         "frozen", "threads", "check_every")
    assert group_keys("outputs") == ("overlap_every", "overlap_dy", "snapshot_every",
                                     "flush_every", "checkpoint_every")
    assert sum(len(group_keys(g)) for g in GROUPS) == len(SCHEMA)
    c = Config(d=0.1, threads=2)
    assert c.physics.d == 0.1 and c.run_control.threads == 2
    assert c.group("numerics").keys() == group_keys("numerics")
    assert c.numerics == "paper"  # the key of that name, not the group
    assert c.outputs.as_dict()["flush_every"] == 100
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.physics.d = 0.2


def test_config_is_frozen_and_replace_makes_a_new_one() -> None:
    c = Config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.Pe = 3.0
    with pytest.raises(TypeError):
        c.derived["alpha"] = 1.0  # read-only mapping
    d = c.replace(Pe=3.0)
    assert (c.Pe, d.Pe) == (2.0, 3.0) and d.vmax == pytest.approx(1.5 * c.vmax)
    assert c.with_(d=0.1).dt_ == 0.25
    with pytest.raises(ConfigError) as ei:
        c.replace(Pe=-1.0)
    assert ei.value.key == "Pe"
    assert pickle.loads(pickle.dumps(d)) == d


def test_derived_values_come_from_the_engine() -> None:
    c = Config()
    assert (c.Lx_, c.dt_, c.L_sub_, c.overlap_every_, c.snapshot_every_) == (128, 0.5, 32, 1000,
                                                                           1000)
    assert c.mu_area_ == pytest.approx(2000 * c.alpha)
    assert (c.alpha, c.kappa, c.V) == (0.1, 0.2, 0.1 * 0.05 / 128)
    assert c.sigma == pytest.approx(math.sqrt(8 * c.kappa * c.alpha / 9))
    assert small().n_droplets == Simulation(small()).n
    assert c.derived["box"] == (32, 32)
    assert Config(Lx=256).engine_params()["Lx"] == 256 and Config(Lx=256).Lx == 256
    assert Config().Lx is None  # given values stay as given; resolved ones are separate


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("xi", -2.0, "xi: must be in (0, 10000], got -2.0"),
        ("d", 0.0, "d: must be finite and > 0, got 0.0"),
        ("L", 0, "L: must be in [1, 65536], got 0"),
        ("threads", -1, "threads: must be in [0, 1024] (0 = all cores), got -1"),
        ("target_error", 0.9, "target_error: must be in (0, 0.5] (relative error of <V_par>), "
                              "got 0.9"),
        ("integrator", "rk4", "integrator: got 'rk4', allowed: \"euler\", \"imex\", \"imex2\", "
                              "\"etd1\", \"etdrk2\""),
        ("sample_every", 1.5, "sample_every: must be an integer, got 1.5"),
        ("Pe", True, "Pe: must be a number, got True"),
        ("frozen", [-1], "frozen: each entry must be >= 0, got -1"),
        ("centers", "abc", "centers: must be a list of [x, y] pairs"),
    ],
)
def test_bad_value_is_one_line_naming_key_and_range(key: str, value, message: str) -> None:
    with pytest.raises(ConfigError) as ei:
        Config(**{key: value})
    assert str(ei.value) == message
    assert ei.value.key == key
    if key in ("xi", "d", "L", "threads", "target_error"):  # range errors: the schema's text
        assert f"must be {SCHEMA[key].range}, got" in message


def test_toml_round_trip_and_normalisation() -> None:
    c = Config(L=64, d=0.1, Pe=9.44, dynamics="allen-cahn", area_constraint="lagrange",
               t_sim=1000, sample_every=100, centers=[(10, 20), (30, 40.5)], frozen=[1, 0, 1],
               checkpoint_every=500, L_sub=40)
    assert c.frozen == [0, 1] and c.centers == [(10.0, 20.0), (30.0, 40.5)]
    assert isinstance(c.t_sim, float) and isinstance(Config(L=64.0).L, int)
    again = Config.from_toml(c.to_toml())
    assert again == c
    assert 'dynamics = "allen-cahn"' in c.to_toml()
    assert Config.from_dict({}).to_dict() == Config().to_dict()
    with pytest.raises(ConfigError, match="did you mean 'packing_fraction'"):
        Config.from_dict({"packing_fracton": 0.5})
    with pytest.raises(ConfigError, match="did you mean 'packing_fraction'") as ei:
        Config(packing_fracton=0.5)
    assert ei.value.key == "packing_fracton"
    assert c.with_overrides(["Pe=2", "integrator=euler"]).Pe == 2.0


def test_readme_example() -> None:
    cfg = rustdrops.Config(L=128, d=0.5, Pe=2.0, t_relax=1e4, t_sim=1e5, sample_every=100)
    assert cfg.dt_ == 0.5 and cfg.n_droplets == 55


def test_checkpoint_header_refuses_old_format_and_names_differing_key() -> None:
    a = Simulation(small())
    st = a.state_bytes()
    assert st[:8] == b"RDCK0002"
    # a checkpoint written before the versioned header: magic RDCK0001 + Debug text + state
    fp = b"Params { l: 64, lx: 64, r: 8.0, ... }"
    old = b"RDCK0001" + len(fp).to_bytes(8, "little") + fp + bytes(64)
    with pytest.raises(CheckpointError) as ei:
        a.load_state(old)
    msg = str(ei.value)
    assert "format version 1" in msg and "reads version 2" in msg and "\n" not in msg
    with pytest.raises(CheckpointError, match="format version 3"):
        a.load_state(b"RDCK0003" + st[8:])
    b = Simulation(small(Pe=3.0))
    with pytest.raises(CheckpointError,
                       match=r"different parameters: Pe = 2\.0 in the checkpoint, 3\.0 here"):
        b.load_state(st)


def test_resume_from_an_old_checkpoint_is_refused_in_one_line(tmp_path, capsys) -> None:
    """A run directory holding a checkpoint written before the versioned header (format 1):
    `rustdrops run --resume` stops with one line naming the version, never misreads it."""
    import json

    from rustdrops.cli import main as cli

    out = tmp_path / "run"
    (out / "parts").mkdir(parents=True)
    fp = b"Params { l: 64, lx: 64, r: 8.0, xi: 2.0, ... }"
    state = b"RDCK0001" + len(fp).to_bytes(8, "little") + fp + bytes(256)
    head = json.dumps({"samples_done": 1, "part": 1, "t": 10.0, "version": "0.1.0"}).encode()
    (out / "checkpoint.bin").write_bytes(len(head).to_bytes(8, "little") + head + state)
    rc = cli(["run", "--set", "L=64", "--set", "t_relax=0", "--set", "t_sim=20",
              "--set", "sample_every=10", "--out", str(out), "--resume", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1, err
    assert err[0].startswith("error: checkpoint: format version 1") and "version 2" in err[0]
