"""Files in and out: trajectory CSV/NPZ, waypoint YAML, the shipped configs, value checks, atomic writes.

Public helpers for the layers above the core (``sim``, ``drivers``, the application):
:func:`write_atomic`, :func:`check_writable`, :func:`check_folder`, :func:`make_folder`, :func:`check_number`, :func:`config_path`, :func:`read_yaml`.
"""

from trajgen.io.configs import config_path, read_yaml
from trajgen.io.files import check_folder, check_writable, make_folder, write_atomic
from trajgen.io.validation import number as check_number

__all__ = ["check_folder", "check_number", "check_writable", "config_path", "make_folder", "read_yaml",
           "write_atomic"]
