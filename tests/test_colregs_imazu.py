import numpy as np
import pytest

from rivernav.colregs import GIVE_WAY, HEAD_ON, OVERTAKING, STAND_ON, classify_pair
from rivernav.errors import RivernavError
from rivernav.scenarios import IMAZU_CASES, ImazuGeometry, imazu_case, open_water


def test_there_are_22_cases_of_one_to_three_targets():
    assert sorted(IMAZU_CASES) == list(range(1, 23))
    assert [len(IMAZU_CASES[n]) for n in (1, 4, 5, 11, 12, 22)] == [1, 1, 2, 2, 3, 3]


@pytest.mark.parametrize("n", sorted(IMAZU_CASES))
def test_every_ship_reaches_the_common_point_at_the_same_time(n):
    geometry = ImazuGeometry()
    case = imazu_case(n, own_speed=3.0, geometry=geometry)
    own_at_cpa = case.start + np.array([0.0, 3.0]) * geometry.time_to_cpa  # own ship heads north
    targets_at_cpa = case.positions + case.velocities * geometry.time_to_cpa
    np.testing.assert_allclose(own_at_cpa, case.cpa, atol=1e-9)
    np.testing.assert_allclose(targets_at_cpa, np.broadcast_to(case.cpa, targets_at_cpa.shape), atol=1e-9)
    speeds = np.hypot(*case.velocities.T)
    np.testing.assert_allclose(speeds, np.where(case.slow, geometry.slow_ratio * 3.0, 3.0))
    grid = open_water()
    assert grid.is_free(np.vstack((case.start, case.goal, case.positions))).all()


@pytest.mark.parametrize("n, expected", [(1, HEAD_ON), (2, GIVE_WAY), (3, OVERTAKING), (4, STAND_ON)])
def test_single_target_cases_classify_as_the_reference_names_them(n, expected):
    case = imazu_case(n)
    heading = np.arctan2(*case.velocities[0][::-1])
    assert classify_pair(case.start, np.pi / 2, case.positions[0], heading) == expected


def test_open_water_has_no_land_and_no_default_route():
    grid = open_water()
    assert not grid.occupancy.any()
    assert grid.default_start is None and grid.default_goal is None


def test_unknown_case_is_one_clear_error():
    with pytest.raises(RivernavError, match="1-22"):
        imazu_case(23)


# ----- perturbed variants: the held-out encounter set ---------------------------------------------
def test_a_variant_is_fixed_by_its_seed_and_moves_every_target_within_its_bounds():
    from rivernav.scenarios import PERTURBATION, imazu_variant

    a, b, c = imazu_variant(14, 7), imazu_variant(14, 7), imazu_variant(14, 8)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.allclose(a.positions, c.positions)
    base = imazu_case(14)
    moved = (np.asarray(a.courses) - np.asarray(base.courses) + 180.0) % 360.0 - 180.0
    assert (np.abs(moved) <= PERTURBATION.course_deg).all() and (np.abs(moved) > 0).all()
    ratio = np.hypot(*a.velocities.T) / 3.0
    assert ((ratio >= PERTURBATION.speed_ratio[0]) & (ratio <= PERTURBATION.speed_ratio[1])).all()
    assert a.variant == 7 and base.variant is None
    np.testing.assert_array_equal(a.start, base.start)


@pytest.mark.parametrize("n", sorted(IMAZU_CASES))
def test_variants_start_their_ships_apart_and_keep_the_slow_target_slow(n):
    from rivernav.scenarios import HELD_OUT_VARIANT_SEEDS, PERTURBATION, imazu_variant

    v = imazu_variant(n, HELD_OUT_VARIANT_SEEDS[0])
    ships = np.vstack((v.start, v.positions))
    gaps = np.hypot(*(ships[:, None] - ships[None]).transpose(2, 0, 1))[np.triu_indices(len(ships), 1)]
    assert gaps.min() >= PERTURBATION.min_start_distance
    speeds = np.hypot(*v.velocities.T) / 3.0
    assert (speeds[list(v.slow)] <= PERTURBATION.slow_ratio[1]).all()


def test_tuning_and_held_out_seeds_never_overlap():
    from rivernav.scenarios import HELD_OUT_VARIANT_SEEDS, TUNING_VARIANT_SEEDS, imazu_variants

    assert not set(TUNING_VARIANT_SEEDS) & set(HELD_OUT_VARIANT_SEEDS)
    variants = imazu_variants([1, 2], cases=[1, 2])
    assert [(v.variant, v.number) for v in variants] == [(1, 1), (1, 2), (2, 1), (2, 2)]
    with pytest.raises(RivernavError, match="seed"):
        imazu_variants([-1], cases=[1])
