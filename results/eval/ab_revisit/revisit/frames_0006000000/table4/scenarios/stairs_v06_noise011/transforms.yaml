ray_key: rays
clip:
  low: 0.1
  high: 8.0
noise:
  std: 0.11
  reclip: true
  enabled: true
ablation:
  rays: []
  mask: null
  fill: null
  p: 0.0
  resample: episode
