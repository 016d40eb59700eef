//! The Zenoh session's config: a Zenoh config file untouched, or one built from the `zenoh`
//! section (mode, listen, connect, multicast scouting off unless turned on).

use super::config::ZenohSection;
use super::error::ServiceError;

/// Builds the session config.
pub fn zenoh_config(section: &ZenohSection) -> Result<zenoh::Config, ServiceError> {
    if let Some(file) = &section.config_file {
        return zenoh::Config::from_file(file).map_err(|e| ServiceError::zenoh(&format!("read config {}", file.display()), e));
    }
    let mut config = zenoh::Config::default();
    let mut insert = |key: &str, value: String| {
        config.insert_json5(key, &value).map_err(|e| ServiceError::zenoh(&format!("set {key} = {value}"), e))
    };
    let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".to_owned());
    insert("mode", format!("\"{}\"", section.mode.as_str()))?;
    if !section.listen.is_empty() {
        insert("listen/endpoints", json(&section.listen))?;
    }
    if !section.connect.is_empty() {
        insert("connect/endpoints", json(&section.connect))?;
    }
    insert("scouting/multicast/enabled", section.multicast.to_string())?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::config::ZenohMode;

    #[test]
    fn section_keys_reach_the_zenoh_config() {
        let section = ZenohSection {
            mode: ZenohMode::Client,
            listen: vec!["tcp/127.0.0.1:17447".into()],
            connect: vec!["tcp/127.0.0.1:17448".into()],
            multicast: false,
            config_file: None,
        };
        let config = zenoh_config(&section).unwrap();
        assert_eq!(config.get_json("mode").unwrap(), "\"client\"");
        assert!(config.get_json("listen/endpoints").unwrap().contains("tcp/127.0.0.1:17447"));
        assert!(config.get_json("connect/endpoints").unwrap().contains("tcp/127.0.0.1:17448"));
        assert_eq!(config.get_json("scouting/multicast/enabled").unwrap(), "false");
        let bad = ZenohSection { listen: vec!["nonsense".into()], ..section };
        assert!(zenoh_config(&bad).is_err());
    }

    #[test]
    fn a_zenoh_config_file_is_used_as_is() {
        let dir = std::env::temp_dir().join(format!("clearway-zenoh-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("zenoh.json5");
        std::fs::write(&file, "{mode: 'router', scouting: {multicast: {enabled: true}}}").unwrap();
        let section = ZenohSection { config_file: Some(file.clone()), ..ZenohSection::default() };
        let config = zenoh_config(&section).unwrap();
        assert_eq!(config.get_json("mode").unwrap(), "\"router\"");
        assert_eq!(config.get_json("scouting/multicast/enabled").unwrap(), "true");
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(zenoh_config(&section).is_err(), "a missing file is an error");
    }
}
