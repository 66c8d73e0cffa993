# A labelled span of SkinFrame messages on one patch: one trajectory of an SMI store.
# START marks the span's first frame, END its last (both inclusive, matched on the
# frames' header.stamp); spans on one patch never overlap.

uint8 START=0
uint8 END=1

std_msgs/Header header  # stamp: header.stamp of the span's first (START) or last (END) frame
uint8 event             # START or END
string patch            # "left" or "right": the span lies on /smi/skin/<patch>
string label            # contact-motion class slug, e.g. torque-left
uint32 steps            # frames in the span; 0 = not known (yet)
string signal_sha256    # SHA-256 of the span's (steps, 301) values, see docs/ros.md; "" = none
string meta_json        # the trajectory's full metadata as one JSON object; "" = none
