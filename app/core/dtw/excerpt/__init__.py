"""Subsequence DTW in long documents: the k best non-overlapping excerpts (slope-limited scan, its SIMD block
and its lower bound) and SPRING, the streaming matcher of live recognition."""
