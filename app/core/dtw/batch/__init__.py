"""One query against many documents: documents packed one per SIMD lane, the all-pairs matrix and the
document library prepared once for many queries."""
