"""sensor_msgs/Image and CompressedImage -> 8-bit grey images for the session (cv2 does the work)."""
import cv2
import numpy as np

from .errors import BagInputError

# ROS Bayer names -> OpenCV codes. OpenCV names a pattern by the second row's second and third
# pixels, so ROS "rggb" is OpenCV "BG" (the same table as cv_bridge).
BAYER_TO_GRAY = {
    "bayer_rggb8": cv2.COLOR_BayerBG2GRAY, "bayer_bggr8": cv2.COLOR_BayerRG2GRAY,
    "bayer_gbrg8": cv2.COLOR_BayerGR2GRAY, "bayer_grbg8": cv2.COLOR_BayerGB2GRAY,
}
COLOR_TO_GRAY = {"bgr8": (3, cv2.COLOR_BGR2GRAY), "rgb8": (3, cv2.COLOR_RGB2GRAY),
                 "bgra8": (4, cv2.COLOR_BGRA2GRAY), "rgba8": (4, cv2.COLOR_RGBA2GRAY)}
ENCODINGS = sorted(["mono8", "8UC1", "mono16", "16UC1", *BAYER_TO_GRAY, *COLOR_TO_GRAY])
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8\xff"


def _bytes_per_pixel(enc):
    if enc in ("mono16", "16UC1"):
        return 2
    if enc in COLOR_TO_GRAY:
        return COLOR_TO_GRAY[enc][0]
    return 1


def raw_to_gray(msg, where):
    """Grey uint8 array of a sensor_msgs/Image. `where` names topic and time for errors."""
    enc = msg.encoding
    if enc not in ENCODINGS:
        raise BagInputError(f"{where}: image encoding '{enc}' is not supported "
                            f"(supported: {', '.join(ENCODINGS)})")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    bpp = _bytes_per_pixel(enc)
    data = msg.data
    if h <= 0 or w <= 0:
        raise BagInputError(f"{where}: image has size {w} x {h}")
    if step < w * bpp:
        raise BagInputError(f"{where}: step {step} is smaller than width {w} x {bpp} bytes")
    # The check that keeps a corrupt header from reading past the buffer: the data must hold
    # exactly height rows of `step` bytes (no allocation depends on the header's numbers).
    if len(data) != h * step:
        raise BagInputError(f"{where}: data has {len(data)} bytes but height x step = {h} x {step} = "
                            f"{h * step} (corrupt or truncated message)")
    rows = np.frombuffer(data, dtype=np.uint8).reshape(h, step)[:, :w * bpp]
    if bpp == 2:
        dt = ">u2" if msg.is_bigendian else "<u2"
        # mono16 keeps its most significant 8 bits (a linear scale, no stretching).
        return (np.ascontiguousarray(rows).view(dt).reshape(h, w) >> 8).astype(np.uint8)
    if enc in COLOR_TO_GRAY:
        return cv2.cvtColor(np.ascontiguousarray(rows).reshape(h, w, bpp), COLOR_TO_GRAY[enc][1])
    if enc in BAYER_TO_GRAY:
        return cv2.cvtColor(np.ascontiguousarray(rows), BAYER_TO_GRAY[enc])
    return np.ascontiguousarray(rows)


def compressed_to_gray(msg, where):
    """(grey uint8 array, original bytes or None, extension). The original bytes are kept when the
    compressed image already is 8-bit grey PNG/JPEG: it is then written as it is."""
    data = bytes(msg.data)
    if data.startswith(PNG_MAGIC):
        ext = "png"
    elif data.startswith(JPEG_MAGIC):
        ext = "jpg"
    else:
        raise BagInputError(f"{where}: CompressedImage (format '{msg.format}') is neither PNG nor "
                            "JPEG data")
    img = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise BagInputError(f"{where}: CompressedImage (format '{msg.format}') does not decode")
    if img.ndim == 2 and img.dtype == np.uint8:
        return img, data, ext
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    elif img.dtype != np.uint8:
        raise BagInputError(f"{where}: CompressedImage of pixel type {img.dtype} is not supported")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    return img, None, "png"
