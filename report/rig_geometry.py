"""The rig's relative rotation as the reports print it (docs/conventions.md)."""
import math

import mrcal


def roll_pitch_yaw_deg(rt_right_left):
    """Relative roll, pitch, yaw of the right camera in degrees, from mrcal's rt_right_left:
    left_from_right = Ry(yaw) Rx(pitch) Rz(roll)."""
    R = mrcal.R_from_r(rt_right_left[:3]).T  # left_from_right
    # Ry(a) Rx(b) Rz(c): third column (sin a cos b, -sin b, cos a cos b), second row
    # (cos b sin c, cos b cos c, -sin b).
    yaw = math.atan2(R[0, 2], R[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -R[1, 2])))
    roll = math.atan2(R[1, 0], R[1, 1])
    return {"roll_deg": math.degrees(roll), "pitch_deg": math.degrees(pitch), "yaw_deg": math.degrees(yaw)}
