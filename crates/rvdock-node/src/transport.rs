//! The Zenoh session of a node: peer mode, no multicast scouting, explicit endpoints.
//!
//! Every node opens one peer-mode session. By default it listens on the loopback interface
//! only (`tcp/127.0.0.1:0`, a port the system picks) and connects to the endpoints it is
//! given; gossip over those sessions lets the peers find and connect to each other. Multicast
//! scouting is off, so a node sends nothing to any interface it was not told to use. To spread
//! a run over several machines, give `--listen tcp/<address>:<port>` on one node and
//! `--connect` to it on the others (`docs/nodes.md`).

use std::time::Duration;

use zenoh::{Config, Session, Wait};

/// Where a node listens and what it connects to.
#[derive(Debug, Clone, Default)]
pub struct Endpoints {
    /// Listen endpoints (`tcp/127.0.0.1:0` when empty).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// A Zenoh configuration file (JSON5) to start from: access control, TLS, authentication
    /// (`docs/nodes.md`). The mode, the endpoints and multicast scouting are set over it.
    pub config_file: Option<std::path::PathBuf>,
}

/// The loopback endpoint a node listens on by default.
pub const LOOPBACK_ANY_PORT: &str = "tcp/127.0.0.1:0";

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_owned())
}

/// The Zenoh configuration of a node.
pub fn config(ep: &Endpoints) -> Result<Config, String> {
    let mut c = match &ep.config_file {
        Some(p) => Config::from_file(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => Config::default(),
    };
    let listen = if ep.listen.is_empty() {
        vec![LOOPBACK_ANY_PORT.to_owned()]
    } else {
        ep.listen.clone()
    };
    let set = |c: &mut Config, k: &str, v: &str| {
        c.insert_json5(k, v)
            .map_err(|e| format!("zenoh configuration {k} = {v}: {e}"))
    };
    set(&mut c, "mode", "\"peer\"")?;
    set(&mut c, "listen/endpoints", &json_list(&listen))?;
    set(&mut c, "connect/endpoints", &json_list(&ep.connect))?;
    set(&mut c, "scouting/multicast/enabled", "false")?;
    // Retry a connection to a node that is not up yet every 0.1 s to 1 s (not 1 s to 4 s).
    set(
        &mut c,
        "connect/retry",
        "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}",
    )?;
    Ok(c)
}

/// Open a node's session.
pub fn open(ep: &Endpoints) -> Result<Session, String> {
    let c = config(ep)?;
    zenoh::open(c)
        .wait()
        .map_err(|e| format!("opening the zenoh session: {e}"))
}

/// `ep` with a free port in place of port 0 (`tcp/<host>:0`), so that a node can say where it
/// listens before it opens its session; other endpoints as they are.
pub fn with_free_port(ep: &str) -> Result<String, String> {
    let Some(addr) = ep.strip_prefix("tcp/") else {
        return Ok(ep.to_owned());
    };
    let Some(host) = addr.strip_suffix(":0") else {
        return Ok(ep.to_owned());
    };
    let bind = format!("{}:0", host.trim_start_matches('[').trim_end_matches(']'));
    let l = std::net::TcpListener::bind(&bind)
        .or_else(|_| std::net::TcpListener::bind(format!("[{}]:0", host.trim_matches(['[', ']']))))
        .map_err(|e| format!("{ep}: no free port: {e}"))?;
    let port = l.local_addr().map_err(|e| format!("{ep}: {e}"))?.port();
    Ok(format!("tcp/{host}:{port}"))
}

/// The listen endpoints of `ep` with free ports chosen (loopback when none is given).
pub fn resolved_listen(ep: &Endpoints) -> Result<Vec<String>, String> {
    if ep.listen.is_empty() {
        return Ok(vec![with_free_port(LOOPBACK_ANY_PORT)?]);
    }
    ep.listen.iter().map(|e| with_free_port(e)).collect()
}

/// Wait until `n` other Zenoh sessions are connected to this one, or `timeout` passes.
pub fn wait_for_peers(s: &Session, n: usize, timeout: Duration) -> bool {
    let t0 = std::time::Instant::now();
    loop {
        if s.info().peers_zid().wait().count() >= n {
            return true;
        }
        if t0.elapsed() > timeout {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
