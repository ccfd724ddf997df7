# Camera tracking state of the fusion node (fusion/status), one per depth frame: users gate on it
# (do not trust poses while LOST) and it says why a frame was not integrated into the volume V.
# header.stamp: the depth frame's stamp; header.frame_id: the world frame.
std_msgs/Header header

uint8 BOOTSTRAPPED = 0   # first frame after start or reset: pose from the source or the config
uint8 TRACKING = 1       # aligned by ICP and integrated
uint8 DEGENERATE = 2     # the scene does not constrain all six degrees of freedom; pose kept
uint8 LOST = 3           # alignment failed; pose kept, frame not integrated
uint8 RELOCALISED = 4    # aligned again after a loss, and integrated
uint8 status

# The final ICP alignment behind `status` (zeros when bootstrapped).
float32 rmse             # point-to-plane RMS residual, metres
float32 inlier_ratio     # associated pairs over valid pixels at full resolution
float64 condition        # largest lambda_max/lambda_min of the 6x6 systems (inf when singular)
bool integrated          # whether this frame was fused into V
bool aux_updated          # fusion/aux_gbuffers carries a new set with this frame's stamp
