import dataclasses
import zipfile

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.records import RecordsError, load_records, save_records
from crowdplan.rollout import Case, cases_for, run_episodes


@pytest.fixture(scope="module")
def cfg():
    return load_config(overrides=["sim.n_humans=3", "sim.time_limit_s=4.0", "reward.collision=-0.5", "seed=3"])


@pytest.fixture(scope="module")
def recs(cfg):
    out = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 3), np.random.default_rng(0))
    rng = np.random.default_rng(2)
    # Extras of different kinds and one record without them: all must survive the trip.
    out[0] = dataclasses.replace(
        out[0],
        extras={
            "attention": rng.random((out[0].steps, 3)).astype(np.float32),
            "action_values": rng.normal(size=(out[0].steps, 81)),
        },
    )
    out[2] = dataclasses.replace(out[2], case=Case("val", 17, 5), extras={"flag": np.ones(out[2].steps, dtype=bool)})
    return out


def _assert_same(a, b):
    assert a.case == b.case and a.outcome is b.outcome
    assert a.time_s == b.time_s and a.time_step_s == b.time_step_s
    for f in ("robot", "humans", "human_goals", "velocities", "action_index", "rewards", "min_separation_m"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), f
    for group in ("reward_terms", "extras"):
        da, db = getattr(a, group), getattr(b, group)
        assert sorted(da) == sorted(db)
        for k in da:
            assert da[k].dtype == db[k].dtype and np.array_equal(da[k], db[k]), (group, k)


def test_round_trip_keeps_every_field_and_the_config(tmp_path, recs, cfg):
    path = save_records(recs, tmp_path / "eval.rec", cfg)
    assert path == tmp_path / "eval.rec" and path.is_file()  # the name is used as given
    loaded, cfg2 = load_records(path)
    assert cfg2 == cfg
    assert len(loaded) == len(recs)
    for a, b in zip(recs, loaded, strict=True):
        _assert_same(a, b)


def test_file_is_compact(tmp_path, recs, cfg):
    many = [dataclasses.replace(r, extras={}) for r in recs] * 20
    path = save_records(many, tmp_path / "r.npz", cfg)
    raw = sum(r.robot.nbytes + r.humans.nbytes + r.velocities.nbytes + r.rewards.nbytes for r in many)
    assert path.stat().st_size < raw / 2  # compressed
    one = save_records(many[:1], tmp_path / "one.npz", cfg)
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(one) as z1:
        assert len(z.namelist()) == len(z1.namelist())  # ragged storage: a fixed set of arrays, not one per episode


@pytest.mark.parametrize("content", [b"", b"not a zip at all", b"PK\x03\x04garbage"])
def test_corrupt_file_is_a_one_line_error(tmp_path, content):
    path = tmp_path / "bad.npz"
    path.write_bytes(content)
    with pytest.raises(CrowdplanError) as err:
        load_records(path)
    assert "\n" not in str(err.value) and "bad.npz" in str(err.value)


def test_truncated_file_is_an_error(tmp_path, recs, cfg):
    path = save_records(recs, tmp_path / "r.npz", cfg)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordsError):
        load_records(path)


def test_foreign_npz_is_rejected(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, x=np.arange(3))
    with pytest.raises(RecordsError, match="not a crowdplan records file"):
        load_records(path)


def test_missing_file_and_empty_list(tmp_path, cfg):
    with pytest.raises(RecordsError, match="does not exist"):
        load_records(tmp_path / "nope.npz")
    with pytest.raises(RecordsError, match="no episodes"):
        save_records([], tmp_path / "x.npz", cfg)


def test_non_numeric_extras_are_refused_on_save(tmp_path, recs, cfg):
    bad = dataclasses.replace(recs[0], extras={"names": np.array(["a"] * recs[0].steps, dtype=object)})
    with pytest.raises(RecordsError, match="numeric"):
        save_records([bad], tmp_path / "x.npz", cfg)
    assert not list(tmp_path.iterdir())  # nothing half-written left behind


def test_obstacle_scenes_keep_their_obstacles_and_open_files_stay_without(tmp_path):
    corridor = load_config(overrides=["sim.n_humans=2", "sim.time_limit_s=2.0", "world.scene=corridor"])
    recs = run_episodes(corridor, OrcaPolicy(corridor.orca), cases_for("test", 2), np.random.default_rng(0))
    assert recs[0].obstacle_segments.shape == (6, 2, 2)
    path = save_records(recs, tmp_path / "corridor.npz", corridor)
    again, cfg = load_records(path)
    assert cfg == corridor
    np.testing.assert_array_equal(again[1].obstacle_segments, recs[1].obstacle_segments)
    plain = load_config(overrides=["sim.n_humans=2", "sim.time_limit_s=2.0"])
    recs = run_episodes(plain, OrcaPolicy(plain.orca), cases_for("test", 1), np.random.default_rng(0))
    path = save_records(recs, tmp_path / "open.npz", plain)
    with np.load(path) as npz:
        assert not any(k.startswith("obstacle") for k in npz.files)
    assert load_records(path)[0][0].obstacle_segments.shape == (0, 2, 2)
