//! Who may use the machine: users from a TOML file with Argon2id password hashes (PHC
//! strings, RFC 9106), in two roles. Observers read and subscribe; operators also call
//! the methods and write. Anonymous sessions (only on an unsecured loopback endpoint,
//! asked for explicitly) read and nothing more.
//!
//! ```toml
//! [[users]]
//! name = "plc"
//! role = "operator"
//! password_argon2 = "$argon2id$v=19$m=19456,t=2,p=1$..."
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use argon2::password_hash::{PasswordHash, PasswordHasher, PasswordVerifier, SaltString};
use argon2::Argon2;
use serde::Deserialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Observer,
    Operator,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct UserEntry {
    name: String,
    role: Role,
    password_argon2: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct UsersFile {
    users: Vec<UserEntry>,
}

/// The users, by name: their role and password hash.
#[derive(Debug, Clone, Default)]
pub struct Users {
    users: BTreeMap<String, (Role, String)>,
    /// A hash of nothing, verified for a name nobody has, so that an unknown name costs
    /// what a wrong password costs and the answer's timing does not tell which names exist.
    decoy: String,
}

impl Users {
    /// Reads a users file; Err names the file, the key and the reason.
    pub fn load(path: &Path) -> Result<Users, String> {
        let text = delta_twin_core::read_text(path).map_err(|e| e.to_string())?;
        let file: UsersFile = toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.to_string().trim_end()))?;
        let mut users = BTreeMap::new();
        for (k, u) in file.users.into_iter().enumerate() {
            if u.name.is_empty() {
                return Err(format!("{}: key `users[{k}].name`: must not be empty", path.display()));
            }
            if PasswordHash::new(&u.password_argon2).is_err() {
                return Err(format!(
                    "{}: key `users[{k}].password_argon2`: not a PHC hash string (make one with `delta-twin serve --hash-password`)",
                    path.display()
                ));
            }
            if users.insert(u.name.clone(), (u.role, u.password_argon2)).is_some() {
                return Err(format!("{}: key `users[{k}].name`: {:?} is listed twice", path.display(), u.name));
            }
        }
        let decoy = hash_password("decoy: no user has this password")?;
        Ok(Users { users, decoy })
    }

    /// The user's role when the password is right. An unknown name is verified against
    /// the decoy hash, so it takes as long to refuse as a wrong password.
    pub fn check(&self, name: &str, password: &str) -> Option<Role> {
        let (role, hash) = match self.users.get(name) {
            Some((role, hash)) => (Some(*role), hash),
            None => (None, &self.decoy),
        };
        let parsed = PasswordHash::new(hash).ok()?;
        let verified = Argon2::default().verify_password(password.as_bytes(), &parsed).is_ok();
        role.filter(|_| verified)
    }

    pub fn role(&self, name: &str) -> Option<Role> {
        self.users.get(name).map(|u| u.0)
    }

    pub fn names(&self) -> impl Iterator<Item = &String> {
        self.users.keys()
    }

    pub fn is_empty(&self) -> bool {
        self.users.is_empty()
    }
}

/// An Argon2id hash of `password` with a fresh random salt, as a PHC string.
pub fn hash_password(password: &str) -> Result<String, String> {
    let salt = SaltString::generate(&mut argon2::password_hash::rand_core::OsRng);
    Argon2::default().hash_password(password.as_bytes(), &salt).map(|h| h.to_string()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// The median time of five checks.
    fn median_s(users: &Users, name: &str, password: &str) -> f64 {
        let mut t: Vec<f64> = (0..5)
            .map(|_| {
                let start = Instant::now();
                assert_eq!(users.check(name, password), None);
                start.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[2]
    }

    /// Refusing a name nobody has costs an Argon2 verification, as a wrong password does;
    /// without the decoy it would cost nothing, and the timing would tell which names exist.
    #[test]
    fn an_unknown_name_takes_as_long_to_refuse_as_a_wrong_password() {
        let path = std::env::temp_dir().join(format!("delta-twin-users-{}.toml", std::process::id()));
        let hash = hash_password("plc-secret").unwrap();
        std::fs::write(&path, format!("[[users]]\nname = \"plc\"\nrole = \"operator\"\npassword_argon2 = \"{hash}\"\n")).unwrap();
        let users = Users::load(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(users.check("plc", "plc-secret"), Some(Role::Operator));
        let (wrong, unknown) = (median_s(&users, "plc", "guess"), median_s(&users, "mallory", "guess"));
        // both are one Argon2id verification (about 20 ms here); a lookup alone takes µs
        assert!(unknown > 0.5 * wrong && unknown < 2.0 * wrong, "unknown name {unknown} s, wrong password {wrong} s");
    }
}
