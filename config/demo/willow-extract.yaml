# Extractor options for the Willow Garage office map of the demo: a robot, not a car.
extractor:
  vehicle_radius_m: 0.3
