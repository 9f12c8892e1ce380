version: 1
name: python_tag
skeleton: !!python/object/apply:os.system ["echo pwned"]
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}
