"""The cross-modal benchmark on HDM05 cut motions: the protocol as data.

The paper (Sect. 4) queries DB_c3d (virtual sensors of HDM05 mocap, ten classes
of ten instances) with DB_xse (real Xsens MTx recordings of the same classes).
Real MTx recordings of HDM05 motions do not exist, so this benchmark:

* **database** -- the cut motions of actors ``bd``, ``bk``, ``dg`` as virtual
  sensors from the skeleton (bone placements, ``resources/placements``);
* **queries** -- the cut motions of actors ``mm`` and ``tr``, other people than
  the database's, turned into simulated MTx recordings
  (:mod:`app.core.retrieval.simulation`: 100 Hz, data-sheet noise, random
  mounting error per sensor).

The HDM05 cut classes are not the paper's ten classes (Fig. 4 a).  Two of them
correspond: ``jogLeftCircle4StepsRstart`` to the paper's jogging (JO) and
``rotateArmsBothBackward1Reps`` to arm rotation backwards (RB).  The paper's
text (Sect. 4.2) gives averaged maximum F-measures for some classes only; they
are in :data:`PAPER_MAX_F` (None where the text gives no value).
"""

from __future__ import annotations

import re

DATABASE_ACTORS = ("bd", "bk", "dg")
QUERY_ACTORS = ("mm", "tr")

#: HDM05 cut class -> the paper's class it corresponds to (code, name).
PAPER_CLASS = {"jogLeftCircle4StepsRstart": ("JO", "jogging"),
               "rotateArmsBothBackward1Reps": ("RB", "rotate arms backwards")}

#: Averaged maximum F-measure printed in the paper's Sect. 4.2, per paper class and feature set.
PAPER_MAX_F = {"JO": {"a": None, "ahat": 1.00, "ghat": 0.97},
               "RB": {"a": 0.39, "ahat": 0.43, "ghat": 0.64},
               # classes without an HDM05 cut counterpart, for the record:
               "CW": {"a": 0.35, "ahat": None, "ghat": 0.97},
               "JJ": {"a": None, "ahat": None, "ghat": 0.98},
               "RF": {"a": 0.33, "ahat": 0.492, "ghat": 0.79},
               "PU": {"a": 0.66, "ahat": 0.62, "ghat": 0.50}}


def paper_value(hdm05_class: str, feature_set: str) -> float | None:
    """The paper's averaged maximum F-measure for the class corresponding to ``hdm05_class``, if printed."""
    code = PAPER_CLASS.get(hdm05_class, (None,))[0]
    return PAPER_MAX_F.get(code, {}).get(feature_set)


def abbreviations(classes) -> dict[str, str]:
    """Short codes for class names, like the paper's two-letter ones.

    The first letters of the first two words (camelCase, snake_case, digits
    split); one-word names give their first two letters; clashes get a digit.
    """
    out, used = {}, set()
    for name in classes:
        words = [w for w in re.findall(r"[A-Z]?[a-z]+|[A-Z]+(?![a-z])|\d+", str(name).replace("_", " ")) if w]
        code = (words[0][:2] if len(words) == 1 else words[0][0] + words[1][0]).upper() if words else "?"
        base, n = code, 2
        while code in used:
            code, n = f"{base}{n}", n + 1
        used.add(code)
        out[name] = code
    return out
