"""tact.learn equals `tact learn` bit for bit (the JSON files are byte-identical), with every option;
the skill's accessors, save/load and reproduction."""

import numpy as np
import pytest

import tact

OPTION_SETS = [
    ({}, {}),
    ({"range": "wam"}, {"range": "wam"}),
    (
        {"kp": 100.0, "kv": 15.0, "alpha": 3.0, "cov_norm": "n", "reg": 1e-3, "kp_min": 50.0, "kp_max": 300.0},
        {"kp": 100.0, "kv": 15.0, "alpha": 3.0, "cov-norm": "n", "reg": 1e-3, "kp-min": 50.0, "kp-max": 300.0},
    ),
    ({"reg_rel": 1e-4, "range": "wam", "kp_max": 1500.0}, {"reg-rel": 1e-4, "range": "wam", "kp-max": 1500.0}),
]


def cli_args(options):
    args = []
    for k, v in options.items():
        args += [f"--{k}", v]
    return args


@pytest.mark.parametrize("python_options,cli_options", OPTION_SETS)
@pytest.mark.parametrize("task,states", [("tray", 6), ("ironing", 8)])
def test_learn_equals_the_cli_bit_for_bit(cli, tmp_path, task, states, python_options, cli_options):
    demos_csv = tmp_path / "demos.csv"
    cli("demos", "--task", task, "--count", 5, "--seed", 3, "--out", demos_csv)
    out = tmp_path / "cli.json"
    cli("learn", "--demos", demos_csv, "--states", states, "--out", out, *cli_args(cli_options))
    skill = tact.learn(demos_csv, states=states, **python_options)
    mine = tmp_path / "python.json"
    skill.save(mine)
    assert mine.read_bytes() == out.read_bytes()
    # The same demonstrations read into Python first, and the CLI's file loaded back.
    assert tact.learn(tact.read_demos(demos_csv), states=states, **python_options) == skill
    assert tact.Skill.load(out) == skill


def test_synthetic_demos_equal_the_cli(cli, tmp_path):
    path = tmp_path / "cli.csv"
    cli("demos", "--task", "ironing", "--count", 4, "--seed", 9, "--out", path)
    mine = tmp_path / "python.csv"
    tact.write_demos(mine, tact.synthetic_demos("ironing", count=4, seed=9))
    assert mine.read_bytes() == path.read_bytes()


def test_learning_from_arrays_equals_learning_from_csv(cli, tmp_path):
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 1.0, 101)
    arrays = [
        np.stack([np.sin(t + 0.02 * k), np.cos(2 * t) + 0.01 * rng.standard_normal(101), t * t], axis=1)
        for k in range(4)
    ]
    csv = tmp_path / "demos.csv"
    with open(csv, "w") as f:
        f.write("demo,t,x,y,z\n")
        for k, a in enumerate(arrays):
            for n, row in enumerate(a):
                f.write(f"{k + 1},{n * 0.01!r}," + ",".join(repr(float(x)) for x in row) + "\n")
    out = tmp_path / "cli.json"
    cli("learn", "--demos", csv, "--states", 4, "--out", out)
    from_arrays = tact.learn(arrays, states=4, dt=0.01)
    assert from_arrays.to_json() + "\n" == out.read_text()
    demos = [tact.Demonstration(a, dt=0.01, label=str(k + 1)) for k, a in enumerate(arrays)]
    assert tact.learn(demos, states=4) == from_arrays


def test_skill_accessors(tmp_path):
    skill = tact.learn(tact.synthetic_demos("tray", count=7, seed=1), states=6, range="wam")
    k, d = skill.states, skill.dim
    assert (k, d) == (6, 3)
    assert skill.attractors.shape == (6, 3)
    assert skill.covariances.shape == (6, 3, 3)
    assert skill.stiffness.shape == (6, 3, 3)
    assert skill.orientations.shape == (6, 4)
    np.testing.assert_allclose(skill.covariances, np.transpose(skill.covariances, (0, 2, 1)), atol=1e-12)
    eig = np.linalg.eigvalsh(skill.stiffness)
    assert eig.min() >= tact.WAM_SIZING["stiffness_min"] - 1e-9
    assert eig.max() <= tact.WAM_SIZING["stiffness_max"] + 1e-9
    assert skill.params["kp_max"] == tact.WAM_SIZING["stiffness_max"]
    assert skill.stiffness_at(0.0).shape == (3, 3)
    path = tmp_path / "model.json"
    skill.save(path)
    assert tact.Skill.load(path) == skill
    assert tact.Skill.from_json(skill.to_json()) == skill


def test_reproduce_equals_the_cli(cli, tmp_path):
    demos = tmp_path / "demos.csv"
    cli("demos", "--task", "tray", "--seed", 2, "--out", demos)
    model = tmp_path / "model.json"
    cli("learn", "--demos", demos, "--states", 6, "--out", model)
    traj = tmp_path / "traj.csv"
    cli("reproduce", "--model", model, "--out", traj, "--steps", 250)
    rows = np.genfromtxt(traj, delimiter=",", names=True)
    r = tact.Skill.load(model).reproduce(steps=250)
    assert r["x"].shape == (250, 3)
    np.testing.assert_array_equal(r["t"], rows["t"])
    np.testing.assert_array_equal(r["x"], np.stack([rows["x"], rows["y"], rows["z"]], axis=1))
    np.testing.assert_array_equal(r["v"][:, 0], rows["vx"])
    runs = tact.Skill.load(model).reproduce(steps=100, stochastic=3, seed=4)
    assert runs["x"].shape == (3, 100, 3)
    again = tact.Skill.load(model).reproduce(steps=100, stochastic=3, seed=4)
    np.testing.assert_array_equal(runs["x"], again["x"])
