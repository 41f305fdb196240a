//! Client certificates are trusted explicitly: `delta-twin serve --pki DIR --trust
//! CERT.der` files one in the PKI folder's trusted/ under the name the server looks it up
//! by (its common name and SHA-1 thumbprint). A client that is not there is refused with
//! BadCertificateUntrusted and its certificate kept in rejected/, for review.

use std::path::{Path, PathBuf};

use opcua::crypto::{CertificateStore, X509};

/// Files `cert` (DER or PEM) as trusted in `pki`; removes it from rejected/. Returns its path.
pub fn trust_certificate(pki: &Path, cert: &Path) -> Result<PathBuf, String> {
    let bytes = delta_twin_core::read_bytes(cert).map_err(|e| e.to_string())?;
    let x509 = X509::from_der(&bytes)
        .or_else(|_| X509::from_pem(&bytes))
        .map_err(|e| format!("{}: not an X.509 certificate: {e}", cert.display()))?;
    let store = CertificateStore::new(pki);
    store.ensure_pki_path().map_err(|e| format!("{}: {e}", pki.display()))?;
    let name = CertificateStore::cert_file_name(&x509);
    let trusted = store.trusted_certs_dir().join(&name);
    std::fs::write(&trusted, x509.to_der().map_err(|e| format!("{}: {e}", cert.display()))?)
        .map_err(|e| format!("{}: {e}", trusted.display()))?;
    let rejected = store.rejected_certs_dir().join(&name);
    if rejected.exists() {
        std::fs::remove_file(&rejected).map_err(|e| format!("{}: {e}", rejected.display()))?;
    }
    Ok(trusted)
}
