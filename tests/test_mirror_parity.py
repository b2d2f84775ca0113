"""No side preference: success on a mirror image (and with the obstacles moved sideways)
is success on the original. Episode seeds of the dev set (>= 90000); docs/baselines.md."""

import pytest

import baselines
from eval.rollout import run_mixed
from sur_gym.scenarios import SHIPPED_SCENARIOS, load_scenario
from sur_gym.scenarios.variants import mirrored, shifted

SEEDS = range(90000, 90004)


def _successes(policy: str, scenarios) -> list[int]:
    """Successful episodes over SEEDS, per scenario, in one batched run."""
    pairs = [(s, seed) for s in scenarios for seed in SEEDS]
    res = run_mixed(baselines.make_policy(policy), pairs, keep_trajectory=lambda k: False)
    n = len(SEEDS)
    return [sum(r["metrics"]["success"] for r in res[k * n:(k + 1) * n])
            for k in range(len(scenarios))]


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_smc_apf_succeeds_alike_on_the_mirror_image_and_with_shifted_obstacles(name):
    base = load_scenario(name)
    variants = [base, mirrored(base)]
    if any(not ob.is_moving for ob in base.obstacles):
        variants += [shifted(base, 0.15), shifted(base, -0.15)]
    original, mirror, *moved = _successes("smc-apf", variants)
    assert abs(mirror - original) <= 1, (original, mirror)
    assert min([original, mirror, *moved]) >= len(SEEDS) // 2, (original, mirror, moved)


@pytest.mark.parametrize("name", ["pid", "fc", "aco"])
def test_no_baseline_prefers_a_side_on_table3(name):
    """table3 is passable on one side only (the near wall closes the other): a side
    preference would succeed on one of the two images and fail on the other."""
    base = load_scenario("table3")
    original, mirror = _successes(name, [base, mirrored(base)])
    assert abs(mirror - original) <= 2, (original, mirror)


def test_pid_prefers_no_side_where_the_mover_crosses():
    """case3_moving: PID has no moving-obstacle logic, and its look round turned to port
    first: 3 of these 4 dev episodes succeeded as shipped and none on the mirror image,
    a success that came from the side preference (docs/baselines.md, nineteenth
    session); without it, 1 and 0."""
    base = load_scenario("case3_moving")
    original, mirror = _successes("pid", [base, mirrored(base)])
    assert abs(mirror - original) <= 1, (original, mirror)
