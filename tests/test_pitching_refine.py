"""The pitching study's mesh refinement (``ocp.tasks.pitching_study.solve_pitch``): doubling
while verification fails, stopping at the first verified mesh or at ``max_N``.

The NLP is a stand-in (no solve): what is tested is the loop, which a real solve would take
minutes to exercise.
"""

from types import SimpleNamespace

import pytest

from ocp.tasks import pitching_study as ps


class _FakePitch:
    """Verifies from ``N >= verified_from`` on; records the meshes built."""

    built: list = []
    verified_from = 40

    def __init__(self, chain, N, interior=None, **options):
        self.N, self.n_w, self.n_g, self.n_interior = N, 10 * N, 9 * N, 0
        if interior is not None:  # the second stage: the mesh counts once
            _FakePitch.built.append(N)

    def solve(self, prob, guess=None, verify=True, per_interval=20, multipliers=None):
        bad = self.N < _FakePitch.verified_from
        check = SimpleNamespace(relative_difference=0.2 if bad else 0.0, release_velocity=40.0,
                                rom_violation=0.0, rate_violation=0.0)
        return SimpleNamespace(success=True, status="Solve_Succeeded", check=check, release_velocity=40.0,
                               N=self.N, w=None)


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(ps, "SpatialPitch", _FakePitch)
    _FakePitch.built = []
    return _FakePitch


@pytest.mark.parametrize("N, max_N, verified_from, built, ok", [
    (10, 80, 40, [10, 20, 40], True),     # stops at the first verified mesh, not at max_N
    (10, 30, 40, [10, 20], False),        # never beyond max_N: the finest mesh tried is returned
    (40, 80, 40, [40], True),             # verified at once: no refinement
    (40, None, 1000, [40], False),        # max_N defaults to N: one mesh
])
def test_refinement_doubles_until_verified_or_max_N(fake, N, max_N, verified_from, built, ok):
    fake.verified_from = verified_from
    run = ps.solve_pitch(N, problem=SimpleNamespace(chain=None), max_N=max_N)
    assert fake.built == built
    assert run.N == built[-1] and run.result.N == built[-1]
    assert [m[0] for m in run.meshes] == built and run.meshes[-1][1] is ok
    assert all(not m[1] for m in run.meshes[:-1])  # every earlier mesh failed, with its reason
    assert all("differs from the collocated" in m[2] for m in run.meshes[:-1])


def test_max_N_below_N_is_refused(fake):
    with pytest.raises(ValueError, match="max_N must be >= N = 40, got 20"):
        ps.solve_pitch(40, problem=SimpleNamespace(chain=None), max_N=20)
