"""Xsens export files: MT Manager text, DOT CSV, MVN XML, a trial of several units (no live devices: see
``app/io/mtx/`` and ``app/io/xbus/``).

Modules
-------
detect    : :func:`detect_xsens_format`, an export recognised by its content
mtmanager : :func:`read_mtmanager`, MT Manager text exports (one sensor per file)
dot       : :func:`read_xsens_dot`, Xsens DOT CSV exports
mvnx      : :func:`read_mvnx`, the per-sensor data of MVN XML exports
trial     : :func:`read_xsens_trial`, the files of one trial as one recording; :func:`load_device_mapping`
writer    : :func:`write_mtmanager`, MT Manager text exports written (atomic)
table     : low-level parsing shared by the text readers
names     : device ids and body places in Xsens file names and headers
"""
