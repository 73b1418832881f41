"""The stranger's probe of the input contract (tests/stranger.py): a fast share of its cases
here; all of them in CI (``make stranger``)."""

from collections import Counter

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


def test_the_strangers_probe_finds_no_broken_case():
    share = stranger.subset()  # every public name, about a tenth of the cases
    assert {case["public"] for case in share} == {case["public"] for case in stranger.cases()}
    results = stranger.run(share)
    broken = [f"[{r['outcome']}] {r['setup']} {r['call']} -> {r['detail']}" for r in results
              if r["outcome"] in stranger.BREAKS]
    assert not broken, "\n".join(broken)
    assert Counter(r["outcome"] for r in results)["finite, checked"] >= 40
