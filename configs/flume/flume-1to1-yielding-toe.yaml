# The 1:1 flume (flume-1to1.yaml) with a toe that yields: the same flume, layer and flow, with two
# changes the seed paper does not give (docs/flume.md, "A toe that yields", sessions 21-22).
#   - No toe wall: the layer's foot rests on the flume floor and can spread, as the flume's loose
#     toe did, instead of ending against a rigid beam (this project's choice of session 10).
#   - Friction 0.7 (35 degrees, rock on concrete or a filter) between the stones and the core and
#     floor, instead of the paper's calibrated 5.5 on every contact. The stones among themselves
#     keep the paper's model (dem.contact.stone).
# A tilt test of the seed-1 layer moves its first stone at 49 degrees (the base config: 55). In
# four layers' campaigns (sessions 21-22) at most one stone on the core (crest and slope) moved
# beyond half a Dn50 up to 1.4 m/s, and 2-5 moved at 1.7 m/s, as in the flume. The 1:3 variant's
# core holds until 2.0 m/s. The foot on the floor moves on both. docs/flume.md gives every
# layer's counts. The base keeps the paper's parameters as the defaults.
# Run: armorflow run configs/flume/flume-1to1-yielding-toe.yaml --out runs/flume-1to1-yielding-toe
extends: flume-1to1.yaml
run:
  name: flume-1to1-yielding-toe
dem:
  contact:
    wall: {mu: 0.7}
  revetment:
    toe_wall_height: 0
