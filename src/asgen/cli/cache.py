"""``asgen cache``: where the relations cache is, what it holds; clear it."""

from __future__ import annotations

import typer

from asgen.cli.options import CacheDir
from asgen.cli.output import out

cache_app = typer.Typer(help="The relations cache: where it is, what it holds; clear it.")


@cache_app.command("info")
def cache_info(cache_dir: CacheDir = None) -> None:
    """Print the cache folder, its entries and their size."""
    from asgen.relations.cache import RelationsCache, default_cache_folder

    cache = RelationsCache(cache_dir if cache_dir is not None else default_cache_folder())
    entries = cache.entries()
    size = sum(path.stat().st_size for path in entries)
    out.print(f"{cache.folder}: {len(entries)} entries, {size / 1e6:.1f} MB")


@cache_app.command("clear")
def cache_clear(cache_dir: CacheDir = None) -> None:
    """Remove every entry of the relations cache."""
    from asgen.relations.cache import RelationsCache, default_cache_folder

    cache = RelationsCache(cache_dir if cache_dir is not None else default_cache_folder())
    out.print(f"removed {cache.clear()} entries from {cache.folder}")
