"""The tools a user reaches for after a run: ``view`` (one figure of a run file) and
``export`` (its particles as VTK files ParaView opens)."""
