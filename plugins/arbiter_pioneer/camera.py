"""The Pioneer's colour-blob camera (Stage's blobfinder), which sees the cyan door markers."""
from __future__ import annotations

from arbiter_core.robotkit.camera import Blob, BlobView
from arbiter_core.robotkit.camera import BlobCamera as BlobCameraModel

__all__ = ["Blob", "BlobView", "BlobCamera"]


class BlobCamera(BlobCameraModel):
    """The Pioneer's blob camera: 60 degrees, 8 m, an 80 x 60 px image, placed centrally.

    Markers whose centre lies within the ``fov`` (deg, 60) and ``max_range`` (m, 8) and
    that walls do not hide become blobs, largest first; see
    :class:`arbiter_core.robotkit.camera.BlobCamera` for the model and its parameters.
    """

    name = "camera"
