"""Full-body motion from a few inertial units, through a knowledge base of a motion library.

After Tautges et al. 2011 (the paper's ref. [11]): every library frame carries
its pose and its virtual sensors (:mod:`.knowledge_base`); per input frame the
nearest frames are searched (:mod:`.index`), followed as paths through the
library (:mod:`.olng`), blended and refined (:mod:`.synthesis`), causally, by
:class:`Reconstructor` (:mod:`.reconstructor`).  docs/reconstruction.md has
the method, its limits and the measured numbers.
"""

from app.core.reconstruction.knowledge_base import KnowledgeBase, ReconstructionInputError, build_knowledge_base
from app.core.reconstruction.reconstructor import PoseResult, Reconstructor, SensorFrame
from app.core.reconstruction.settings import ReconstructionSettings

__all__ = ["KnowledgeBase", "PoseResult", "ReconstructionInputError", "ReconstructionSettings", "Reconstructor",
           "SensorFrame", "build_knowledge_base"]
