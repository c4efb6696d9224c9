# The 1:3 flume (flume-1to3.yaml) with a toe that yields: the same flume, layer and flow, with two
# changes the seed paper does not give (docs/flume.md, "A toe that yields", sessions 21-22).
#   - No toe wall: the layer's foot rests on the flume floor and can spread, as the flume's loose
#     toe did, instead of ending against a rigid beam (this project's choice of session 10).
#   - Friction 0.7 (35 degrees, rock on concrete or a filter) between the stones and the core and
#     floor, instead of the paper's calibrated 5.5 on every contact. The stones among themselves
#     keep the paper's model (dem.contact.stone).
# A tilt test of the seed-1 layer moves its first stone at a slope of 26.4 degrees (the base
# config: 32.4). In four layers' campaigns (sessions 21-22) no stone on the core (crest and slope)
# moved beyond half a Dn50 up to 1.7 m/s, and 0-3 moved at 2.0 m/s, as in the flume; the 1:1
# variant's core moves from 1.7 m/s. The foot on the floor moves on both. docs/flume.md gives
# every layer's counts. The base keeps the paper's parameters as the defaults.
# Run: armorflow run configs/flume/flume-1to3-yielding-toe.yaml --out runs/flume-1to3-yielding-toe
extends: flume-1to3.yaml
run:
  name: flume-1to3-yielding-toe
dem:
  contact:
    wall: {mu: 0.7}
  revetment:
    toe_wall_height: 0
