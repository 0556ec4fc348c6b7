"""The fleet's certificates for Zenoh's mutual TLS: one fleet CA and, per identity (the router, every
car, the commander, the ground station), a key and a certificate whose common name is the identity,
which the router's access-control list matches (``cert_common_names``).

    python -m sgnav.bridge.certs --out certs --identity router --identity commander --identity gcs \
        --identity robot --identity car_0 ...      (make certs: the SIL fleet's identities)

Each certificate serves both ends of a link (extended key usages serverAuth and clientAuth: a Zenoh
node may listen and connect) and names the hosts it may be reached at (subjectAltName: DNS names and IP
addresses; 127.0.0.1 and localhost by default, ``--host`` adds more). Keys are ECDSA P-256, written
with mode 0600 in a 0700 folder; an existing CA is reused, so cars can be added to a running fleet.
"""

from __future__ import annotations

import argparse
import datetime as dt
import ipaddress
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from sgnav.bridge.messages import check_car_id

log = logging.getLogger("sgnav.bridge")

CA_NAME = "ca"
DEFAULT_HOSTS = ("localhost", "127.0.0.1")
VALID_DAYS = 365


@dataclass(frozen=True)
class Identity:
    """The files of one identity: ``name`` (the certificate's common name), its key and certificate, and
    the fleet CA's certificate that every node verifies its peers against."""

    name: str
    key: Path
    cert: Path
    ca: Path


def identity_files(folder: str | Path, name: str) -> Identity:
    """Where :func:`issue` writes ``name``'s files under ``folder``."""
    folder = Path(folder)
    return Identity(name, folder / f"{name}.key", folder / f"{name}.crt", folder / f"{CA_NAME}.crt")


def _write(path: Path, data: bytes, mode: int) -> None:
    """Write ``data`` so that the file never exists with a wider mode than ``mode``."""
    tmp = path.with_name(path.name + ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(tmp, mode)
    os.replace(tmp, path)


def _key_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )


def _name(common_name: str) -> x509.Name:
    return x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "sgnav fleet"),
            x509.NameAttribute(NameOID.COMMON_NAME, common_name),
        ]
    )


def _alt_names(hosts: Sequence[str]) -> x509.SubjectAlternativeName:
    names: list[x509.GeneralName] = []
    for host in hosts:
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    return x509.SubjectAlternativeName(names)


def _ca(folder: Path, now: dt.datetime) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    """The fleet CA in ``folder``, created if it is not there."""
    key_path, cert_path = folder / f"{CA_NAME}.key", folder / f"{CA_NAME}.crt"
    if key_path.is_file() and cert_path.is_file():
        key = serialization.load_pem_private_key(key_path.read_bytes(), password=None)
        if not isinstance(key, ec.EllipticCurvePrivateKey):
            raise ValueError(f"{key_path}: not an ECDSA key")
        return key, x509.load_pem_x509_certificate(cert_path.read_bytes())
    key = ec.generate_private_key(ec.SECP256R1())
    name = _name("sgnav fleet CA")
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=10 * VALID_DAYS))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(False, False, False, False, False, True, True, False, False), critical=True
        )  # keyCertSign, cRLSign
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    _write(key_path, _key_pem(key), 0o600)
    _write(cert_path, cert.public_bytes(serialization.Encoding.PEM), 0o644)
    return key, cert


def issue(folder: str | Path, names: Sequence[str], hosts: Sequence[str] = DEFAULT_HOSTS) -> list[Identity]:
    """Issue a key and certificate for every name in ``names`` (``[a-z0-9_]+``, as car ids), signed by the
    fleet CA in ``folder`` (created if missing); returns their files."""
    if not names:
        raise ValueError("no identities to issue")
    if not hosts:
        raise ValueError("a certificate needs at least one host name or address")
    for name in names:
        check_car_id(name)
        if name == CA_NAME:
            raise ValueError(f"{CA_NAME!r} is the fleet CA's file name, not an identity")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    os.chmod(folder, 0o700)
    now = dt.datetime.now(dt.timezone.utc)
    ca_key, ca_cert = _ca(folder, now)
    out = []
    for name in names:
        key = ec.generate_private_key(ec.SECP256R1())
        cert = (
            x509.CertificateBuilder()
            .subject_name(_name(name))
            .issuer_name(ca_cert.subject)
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=VALID_DAYS))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(
                x509.KeyUsage(True, False, False, False, False, False, False, False, False), critical=True
            )  # digitalSignature: ECDHE key exchange signs, it does not encipher
            .add_extension(
                x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]),
                critical=False,
            )
            .add_extension(_alt_names(hosts), critical=False)
            .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
            .sign(ca_key, hashes.SHA256())
        )
        files = identity_files(folder, name)
        _write(files.key, _key_pem(key), 0o600)
        _write(files.cert, cert.public_bytes(serialization.Encoding.PEM), 0o644)
        out.append(files)
        log.info("issued %s (%s)", files.cert, ", ".join(hosts))
    return out


def ensure(folder: str | Path, names: Sequence[str], hosts: Sequence[str] = DEFAULT_HOSTS) -> list[Identity]:
    """The files of every name in ``names`` under ``folder``, issuing those that are missing (the SIL
    fleet's certificates on first use)."""
    files = [identity_files(folder, n) for n in names]
    missing = [f.name for f in files if not (f.key.is_file() and f.cert.is_file() and f.ca.is_file())]
    if missing:
        issue(folder, missing, hosts)
    return files


def common_name(cert: str | Path) -> str:
    """The common name of the certificate at ``cert``."""
    c = x509.load_pem_x509_certificate(Path(cert).read_bytes())
    return str(c.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sgnav.bridge.certs", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, required=True, help="the fleet's certificate folder")
    p.add_argument("--identity", action="append", required=True, help="a common name ([a-z0-9_]+), repeated")
    p.add_argument(
        "--host", action="append", default=None, help=f"a DNS name or IP (default: {', '.join(DEFAULT_HOSTS)})"
    )
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    issue(args.out, args.identity, args.host or DEFAULT_HOSTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
