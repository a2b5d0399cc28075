"""Retrieval without Qt: opening and searching a library, aligning a hit with its query, evaluating actors."""
