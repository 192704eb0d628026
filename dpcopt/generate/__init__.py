"""Seeded families of constrained scenarios: formations, chains, relays, switching topologies.

Model layer: pure builders that return scenario mappings (SCENARIO.md keys) and
write them as scenario files; nothing here solves. ``dpcopt generate FAMILY
--out DIR`` and the suite file's ``generate:`` entry both call
:func:`generate_family`, so a suite and a folder of generated files hold the
same scenarios for the same keys.
"""

from dpcopt.generate.families import FAMILIES, GENERATE_KEYS, generate_family, write_family

__all__ = ["FAMILIES", "GENERATE_KEYS", "generate_family", "write_family"]
