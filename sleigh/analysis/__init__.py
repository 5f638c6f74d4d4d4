"""The analysis layer: Lyapunov spectra, the stroboscopic map and its classification,
growth, the contact point, diffusion, scattering and the numeric cross-checks of derived
claims, with their fits and error bars in :mod:`sleigh.analysis.stats`. It never imports the
CLI or matplotlib. See docs/architecture.md."""
