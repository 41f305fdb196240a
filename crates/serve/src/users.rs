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
        Ok(Users { users })
    }

    /// The user's role when the password is right.
    pub fn check(&self, name: &str, password: &str) -> Option<Role> {
        let (role, hash) = self.users.get(name)?;
        let parsed = PasswordHash::new(hash).ok()?;
        Argon2::default().verify_password(password.as_bytes(), &parsed).ok().map(|()| *role)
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
