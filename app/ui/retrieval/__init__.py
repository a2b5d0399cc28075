"""The retrieval dock (library, query, ranked table), the paired playback and the evaluation view."""
