"""One query against one document: input checks, the pair kernels (row scan, wavefront, early abandoning) and
the plain reference implementation every kernel is compared with."""
