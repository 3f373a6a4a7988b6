"""Pictures of a run: one `draw_frame` for GIF, MP4, PNG frames and the live viewer; plots.

Owns the canvas interface (`canvas`) and its pygame backend (`pygame_canvas`), the frame model
(`scene`: facts, history, frame), world-to-pixel transforms (`camera`), drawing (`draw`,
`legend`, `style`), the writers (`gif`, `mp4`, `png`, with `output` listening to a run), the
window (`viewer`: the pygame window the `view` subcommand opens) and the matplotlib plots of a
finished run (`plots`). A new plot is one function in `plots.py` (or one module here) using
`matplotlib.figure.Figure` directly, never pyplot.

Only this package imports pygame (and only its backend, writer and viewer modules do), so the
simulation core stays importable and testable without a display or SDL.

May import: `study` (a run's files), `predictors`, `policies`, `sim`, `scenario`, `errors`,
`registry`. Never `envs` or `cli`.
"""
