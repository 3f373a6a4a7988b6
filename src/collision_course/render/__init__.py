"""Pictures of a run: one `draw_frame` for GIF, MP4, PNG frames and the live viewer.

Only this package imports pygame (and only its backend, writer and viewer modules do), so the
simulation core stays importable and testable without a display or SDL.
"""
