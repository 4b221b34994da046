"""Commands that read results files: `flexlink plot` (outputs over time, a sweep's variants
overlaid, one output against a sweep parameter, a snapshot) and the choice of one variant of a
sweep file for the drawing commands."""
from __future__ import annotations

from .runner import EXIT_INPUT, EXIT_OK


def one_variant(ds, variant: int | None):
    """A run-file view of a results file: variant `variant` of a sweep file (required there;
    of a sweep over drive periods, its times up to its own ``end_time``), or the file itself.
    Raises ValueError saying what to give."""
    if "variant" not in ds.dims:
        if variant is not None:
            raise ValueError("--variant is for sweep files (this file has no variants)")
        return ds
    n = ds.sizes["variant"]
    if variant is None or not 0 <= variant < n:
        from ..viz.plots import variant_label

        raise ValueError(f"this is a sweep file of {n} variants: pick one with --variant K "
                         f"(0..{n - 1}), e.g. {variant_label(ds, 0)}")
    one = ds.isel(variant=variant)
    if "end_time" in one and "time" in one.dims:        # flexlink.results.period_outputs
        from ..results.period_outputs import kept

        one = one.isel(time=kept(one["time"].values, float(one["end_time"].values)))
    return one


def run_plot_command(ds, path, variables, *, output=None, snapshot: bool = False,
                     at_time=None, scale=None, color: str = "body", variants=None,
                     against=None, reduce: str = "peak") -> int:
    """What `flexlink plot` does with the results Dataset `ds` read from `path`: list its
    variables (no variables and no snapshot), plot `variables` over time (a sweep file: the
    `variants` overlaid), one output `against` a sweep parameter, or a `snapshot`. Returns
    the exit code (0, or 2 with the message printed)."""
    import typer

    from ..viz.plots import plot_against, plot_series
    from ..viz.plots import snapshot as snap

    if not variables and not snapshot:
        typer.echo("variables over time in " + str(path) + ":")
        for n in ds.data_vars:
            v = ds[n]
            if "time" in v.dims:
                extra = [f"{d}={v.sizes[d]}" for d in v.dims if d not in ("time", "variant")]
                pick = "[K]" if len(extra) == 1 else "[K, L]"
                typer.echo(f"  {n}{pick + ' (' + ', '.join(extra) + ')' if extra else ''}  "
                           f"[{v.attrs.get('units', '')}]  {v.attrs.get('long_name', '')}")
            if str(n).endswith("_sigma_top") and f"{str(n)[:-4]}_bottom" in ds:
                link = str(n)[:-len("_sigma_top")]
                typer.echo(f"  {link}_fibre_stress  [Pa]  both fibres (derived: along "
                           f"'fibre', for --against)")
        scalars = [f"{n} [{ds[n].attrs.get('units', '')}]" for n in ds.data_vars
                   if set(ds[n].dims) <= {"variant"} and ds[n].dtype.kind == "f"]
        if scalars:
            typer.echo("scalars (one per variant in a sweep file): " + ", ".join(scalars))
        if output is None:
            return EXIT_OK
        typer.echo("error: name the variables to plot", err=True)
        return EXIT_INPUT
    if output is None:
        typer.echo("error: give the picture file with -o FILE.png|.svg|.pdf", err=True)
        return EXIT_INPUT
    try:
        if snapshot:
            one = None if variants is None else int(variants)
            snap(one_variant(ds, one), output, time=at_time, scale=scale, color=color)
        elif against is not None:
            if len(variables) != 1:
                raise ValueError("--against plots one output: name exactly one variable")
            plot_against(ds, variables[0], against, output, reduce=reduce)
        else:
            plot_series(ds, variables, output, variants=variants)
    except (KeyError, ValueError) as exc:
        typer.echo(f"error: {exc.args[0] if exc.args else exc}", err=True)
        return EXIT_INPUT
    typer.echo(f"wrote {output}")
    return EXIT_OK
