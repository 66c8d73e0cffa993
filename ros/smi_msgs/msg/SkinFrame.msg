# One skin patch of the Skin-Machine Interface at one 100 Hz tick.
# Layout of values: 43 cells in the canonical (mirrored) cell order, 7 channels a cell
# (f1 f2 f3 p ax ay az), cell-major: values[7 * cell + channel], each in [0, 1].

std_msgs/Header header  # stamp: sensor time of the tick; frame_id: the patch site, e.g. left_patch
uint32 seq              # tick number on the source's 100 Hz clock, shared by both patches
string patch            # "left" or "right"
bool valid              # false: the source flagged this frame unusable (values as sent)
float32[301] values     # the patch frame; fixed length: the layout is part of the type
