"""Access tokens: loopback is open, any other bind address needs a token on every request."""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from collections.abc import Mapping

from smi_console.errors import ConfigError

TOKEN_PARAM = "token"  # query parameter (links, websockets, the viser iframe)
TOKEN_HEADER = "x-smi-token"  # header (scripts)
TOKEN_COOKIE = "smi_token"  # cookie set after the first authorised page load


def is_loopback(host: str) -> bool:
    """Whether ``host`` only accepts connections from this machine."""
    if host in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def resolve_token(host: str, token: str | None) -> str | None:
    """The token the server will require: ``None`` on loopback without one, else given or new.

    Raises:
        ConfigError: a given token is too short to be safe (< 16 characters).
    """
    if token is not None:
        if len(token) < 16:
            raise ConfigError(f"access token must have at least 16 characters, got {len(token)}")
        return token
    if is_loopback(host):
        return None
    return secrets.token_urlsafe(24)


def token_ok(
    expected: str | None,
    *,
    query: Mapping[str, str],
    headers: Mapping[str, str],
    cookies: Mapping[str, str],
) -> bool:
    """Whether a request carries the expected token (always true when none is required)."""
    if expected is None:
        return True
    for given in (query.get(TOKEN_PARAM), headers.get(TOKEN_HEADER), cookies.get(TOKEN_COOKIE)):
        if given and hmac.compare_digest(given.encode(), expected.encode()):
            return True
    auth = headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return hmac.compare_digest(auth[7:].strip().encode(), expected.encode())
    return False
