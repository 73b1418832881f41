"""The stranger's probe of the input contract (tests/stranger.py) covers the public names;
``make stranger`` (in CI) runs its cases, each in a process of its own, which make test leaves
out to stay within 1.5 times make report."""

import stranger

import course
import glider_helpers as gh
import reproduction as rp


def test_the_probe_covers_every_public_function_with_over_500_cases():
    every = stranger.cases()
    assert len(every) >= 500
    public = {name for module in (gh, rp, course) for name in module.__all__
              if callable(getattr(module, name))}
    assert public <= {case["public"] for case in every}
