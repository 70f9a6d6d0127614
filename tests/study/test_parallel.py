"""run_groups: several kinds of jobs on one pool, results in each group's order, a failure kept to its group."""

import os

import pytest

from flexdamp.study.parallel import JobGroup, run_groups, run_jobs


def _square(i):
    return lambda: (i * i, os.getpid())


def _fail():
    raise ValueError("job 1 of the second group")


@pytest.mark.parametrize("workers", [1, 2])
def test_groups_keep_their_order_and_their_own_failures(workers):
    seen = []
    first = JobGroup([_square(i) for i in range(6)], lambda i, r: seen.append(i), costs=[0, 5, 1, 4, 2, 3])
    second = JobGroup([_square(10), _fail, _square(11)])
    third = JobGroup([_square(i) for i in (7, 8)])
    a, b, c = run_groups([first, second, third], workers)
    assert [v for v, _ in a] == [i * i for i in range(6)]  # in the jobs' order, whatever ran first
    assert sorted(seen) == list(range(6))
    assert isinstance(b, ValueError) and "second group" in str(b)
    assert [v for v, _ in c] == [49, 64]
    if workers == 2:
        assert all(pid != os.getpid() for _, pid in a)  # they ran in the pool


def test_run_jobs_raises_the_jobs_exception():
    with pytest.raises(ValueError, match="second group"):
        run_jobs([_square(1), _fail], 2)


@pytest.mark.parametrize("workers", [1, 2])
def test_the_sensitivity_progress_counts_its_runs_up_to_its_total(workers):
    # each job is one actuator system's 4 initials: the progress adds 4 per job and ends at the total
    from flexdamp.scenario import load_scenario
    from flexdamp.study.sensitivity import Variation, plan_sensitivity

    sc = load_scenario(None)
    calls = []
    plan = plan_sensitivity(None, sc, [Variation("motor.R_a", "R_a = 5 Ohm", {"motor": {"R_a": 5.0}},
                                                 ("proof_mass", "reaction_wheel"))],
                            initials=["mode1", "mode2"], on_run=lambda *a: calls.append(a), default_from_study=False)
    plan.group.run(workers)
    # the default and the variation, two systems each (the default: all four), two initials per system
    total = (4 + 2) * 2
    assert calls[0] == ("starting", 0, total)  # told when planned: a display shows the work from its start
    assert [c[2] for c in calls] == [total] * len(calls)
    assert [c[1] for c in calls] == list(range(0, total + 1, 2))
    assert {c[0] for c in calls} >= {"R_a = 5 Ohm: proof_mass", "R_a = 5 Ohm: reaction_wheel", "default: planar_truss"}
