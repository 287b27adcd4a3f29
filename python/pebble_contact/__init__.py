"""pebble_contact: the analytic pebble-contact model, the comet 67P inversion and readers of
the project's files, from the Rust crates of pebble-contact (docs/python.md). CGS units; every
quantity's unit is in its name.

>>> import pebble_contact as pc
>>> pc.contact_model.a_over_rp("ice", phi_s=0.2, v0_cm_s=600)  # doctest: +ELLIPSIS
0.2...
"""

import sys as _sys

from ._table import Table
from ._native import GIT_REVISION, Material, __version__, comet, contact_model, readers

# Make `import pebble_contact.contact_model` work like the attribute access.
for _name in ("contact_model", "comet", "readers"):
    _sys.modules[f"{__name__}.{_name}"] = globals()[_name]
del _name

__all__ = ["Material", "Table", "comet", "contact_model", "readers", "__version__", "GIT_REVISION"]
