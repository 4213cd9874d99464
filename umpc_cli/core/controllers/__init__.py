"""Online controllers: QPs built once per design, only vectors updated per step."""
