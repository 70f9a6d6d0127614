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
