"""The round-off probe's kernel start-up (nbcheck copies it into the probe's own IPython
profile, so it runs as each probed kernel starts; pytest does not collect this file).

It scales g by 1 + 2**-48 in every glider's arguments -- the values the lambdified model
receives -- which moves only the last bits of every computed result.  A stored output that
prints round-off then shows up as a changed number.  The helper itself knows nothing of it.
"""


def _probe() -> None:
    import glider_helpers as gh

    arguments = gh._GliderBehaviour.arguments.fget

    def scaled(glider: object) -> dict[str, float]:
        return {name: value * (1.0 + 2.0**-48) if name == "g" else value
                for name, value in arguments(glider).items()}

    gh._GliderBehaviour.arguments = property(scaled, doc=gh._GliderBehaviour.arguments.__doc__)


_probe()
del _probe
