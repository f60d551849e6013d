"""Vectorised sweeps (``earthpressure.sweep``): every row equals the scalar solve of that
scene, for the mechanisms with ``solve_many`` (coulomb, at-rest, narrow-wedge) and for
the row-by-row fallback (rankine)."""

from __future__ import annotations

import numpy as np
import pytest

import earthpressure as ep
from earthpressure.errors import InvalidInputError

ACTIVE = ep.Scene.model_validate(
    {
        "mode": "active",
        "wall": {"height": 6.0, "friction_angle": 15.0, "batter": 5.0},
        "soil": {"unit_weight": 19.0, "friction_angle": 32.0},
        "backfill": {"slope": 8.0, "surcharge": 12.0},
    }
)


def rows_match(scene, mechanism, vary, keys=("thrust", "horizontal_thrust", "slip_angle")):
    cols = ep.sweep(scene, mechanism, vary)
    n = len(cols["thrust"])
    assert n == int(np.prod([len(v) for v in vary.values()]))
    for i in range(n):
        s = scene.with_values({k: float(cols[k][i]) for k in vary})
        r = ep.solve(s, mechanism)
        for k in keys:
            want = getattr(r, k)
            if want is None:
                continue
            assert cols[k][i] == pytest.approx(want, rel=1e-13, abs=1e-13), (k, i)
    return cols


@pytest.mark.parametrize("mode", ["active", "passive"])
def test_coulomb_sweep_equals_scalar_solves(mode):
    """Coulomb's closed form, vectorised over φ, δ and β with a surcharge."""
    s = ACTIVE.with_values({"mode": mode})
    rows_match(
        s,
        "coulomb",
        {
            "soil.friction_angle": [28.0, 32.0, 36.0],
            "wall.friction_angle": [0.0, 10.0, 20.0],
            "backfill.slope": [-5.0, 0.0, 8.0],
        },
    )


def test_at_rest_sweep_equals_scalar_solves():
    s = ACTIVE.with_values({"mode": "at-rest", "wall.batter": 0.0, "backfill.slope": 0.0})
    rows_match(
        s,
        "at-rest",
        {"soil.friction_angle": np.linspace(20, 40, 5), "backfill.surcharge": [0.0, 50.0]},
        keys=("thrust",),
    )


def test_rankine_falls_back_to_row_by_row():
    """No solve_many: the sweep solves each re-validated scene (same results)."""
    s = ACTIVE.with_values({"wall.batter": 0.0, "soil.cohesion": 10.0})
    rows_match(s, "rankine", {"backfill.slope": [0.0, 10.0, 20.0]}, keys=("thrust",))


def test_bad_rows_are_named():
    """A row outside a mechanism's domain is refused with its index, not NaN."""
    with pytest.raises(InvalidInputError, match=r"soil\.cohesion\[1\]"):
        ep.sweep(ACTIVE, "coulomb", {"soil.cohesion": [0.0, 5.0]})
    with pytest.raises(InvalidInputError, match=r"beta\[2\]"):  # β >= φ: no active wedge
        ep.sweep(ACTIVE, "coulomb", {"backfill.slope": [0.0, 10.0, 35.0]})
    with pytest.raises(InvalidInputError, match=r"backfill\.slope\[1\]"):
        ep.sweep(ep.default_scene(), "narrow-wedge", {"backfill.slope": [0.0, 5.0]})


def test_defaults_follow_their_keys():
    """δ1 absent means δ1 = δ on every row; no softening table means no softening."""
    s = ep.default_scene().with_values({"soil.softening": None})
    cols = rows_match(
        s,
        "narrow-wedge",
        {"wall.friction_angle": [0.0, 5.0, 11.0], "soil.friction_angle": [25.0, 33.0]},
    )
    assert np.all(cols["friction_angle"] == np.repeat([[25.0, 33.0]], 3, axis=0).reshape(-1))
    with pytest.raises(InvalidInputError, match=r"soil\.softening"):
        ep.sweep(s, "narrow-wedge", {"soil.softening.kappa": [1.0, 2.0]})


def test_compare_marks_approximate_results():
    """Side by side, a mechanism that is not exact for the scene says why in its notes."""
    comp = ep.compare(ep.default_scene())
    notes = {r.mechanism: r.notes for r in comp.results}
    assert notes["coulomb"][0].startswith("approximate here:")
    assert "critical width" in notes["coulomb"][0]
    assert not any(n.startswith("approximate") for n in notes["narrow-wedge"])


@pytest.mark.parametrize(
    ("name", "scene"),
    [
        ("narrow-wedge", ep.default_scene()),
        ("arching", ep.default_scene().with_values({"mode": "active", "soil.cohesion": 5.0})),
    ],
)
def test_a_mechanism_that_blocks_itself_gets_every_row_in_one_call(monkeypatch, name, scene):
    """``sweep`` gives ``solve_many`` blocks of ``BLOCK_ROWS`` rows, but every row in one
    call to a mechanism that declares ``blocks_itself`` (narrow-wedge, arching: their
    kernels work in blocks of 32768 rows), with the same numbers in every column."""
    import earthpressure.api as api

    mech = type(ep.default_host().mechanism(name))
    assert mech.blocks_itself
    calls: list[int] = []
    solve_many = mech.solve_many

    def spy(self, columns, *, mode):
        calls.append(max(np.size(v) for v in columns.values()))
        return solve_many(self, columns, mode=mode)

    monkeypatch.setattr(mech, "solve_many", spy)
    monkeypatch.setattr(api, "BLOCK_ROWS", 1000)
    vary = {"backfill.width": np.linspace(1, 30, 50), "wall.displacement": np.linspace(0, 1.2, 50)}
    one = ep.sweep(scene, name, vary)
    assert calls == [2500]
    calls.clear()
    monkeypatch.setattr(mech, "blocks_itself", False)
    blocks = ep.sweep(scene, name, vary)
    assert calls == [1000, 1000, 500]
    assert one.keys() == blocks.keys()
    for k in one:
        np.testing.assert_array_equal(one[k], blocks[k], err_msg=k)
