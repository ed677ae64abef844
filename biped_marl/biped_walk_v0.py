"""biped_walk_v0 was the first release; its behaviour is gone, so its name is retired.

PettingZoo's convention is that a version number names one behaviour: v1 changed how resets,
``state()`` and malformed actions behave (``biped_walk_v1``'s version history), so an alias
would promise v0's behaviour and give v1's. Importing this module says so.
"""

raise ImportError("biped_marl.biped_walk_v0 is retired: its behaviour changed in v1 (see the "
                  "version history in docs/environment.md); use "
                  "`from biped_marl import biped_walk_v1`")
