"""MJCF scenes of the lab, shipped inside grasplab as grasplab.assets."""
