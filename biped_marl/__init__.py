"""biped_marl: a two-agent biped balance env (PettingZoo) and the GAFRL learners that use it.

One import root: ``biped_marl`` (the env), ``biped_marl.agents`` (the learners) and
``biped_marl.workers`` (the Ray pool, training loop and CLIs). In the source tree the last two
sit beside this package (``agents/``, ``workers/``), and an install puts them inside it. So
that a checkout imported without installing still finds them, they are looked up there too.
"""

from importlib import metadata as _metadata
from pathlib import Path as _Path

try:
    __version__ = _metadata.version("biped_marl")
    """The installed package's version (pyproject.toml)."""
except _metadata.PackageNotFoundError:  # a source checkout imported without installing
    __version__ = "0+unknown"

_ROOT = _Path(__file__).resolve().parent.parent
if not (_Path(__file__).resolve().parent / "agents").is_dir() and \
        (_ROOT / "agents" / "__init__.py").is_file() and (_ROOT / "pyproject.toml").is_file():
    __path__.append(str(_ROOT))  # a source checkout: biped_marl.agents is <root>/agents
