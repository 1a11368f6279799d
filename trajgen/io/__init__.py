"""Files: atomic writes, YAML reading, the shipped configs, one-line value checks, the CSV number text.

Public helpers for the layers above the core (``sim``, ``drivers``, the application):
:func:`write_atomic`, :func:`check_writable`, :func:`check_folder`, :func:`make_folder`, :func:`config_path`,
:func:`read_yaml`, and the one-line value checks of config files :func:`check_number`, :func:`check_keys`,
:func:`check_vector`, :func:`check_per_joint`, :func:`check_flag` (see :mod:`trajgen.io.validation`).
"""

from trajgen.io.configs import config_path, read_yaml
from trajgen.io.files import check_folder, check_writable, make_folder, write_atomic
from trajgen.io.validation import check_flag, check_keys, check_per_joint, check_vector, renamed_key
from trajgen.io.validation import number as check_number

__all__ = ["check_flag", "check_folder", "check_keys", "check_number", "check_per_joint", "check_vector",
           "check_writable", "config_path", "make_folder", "read_yaml", "renamed_key", "write_atomic"]
