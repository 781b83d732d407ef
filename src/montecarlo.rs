//! Monte Carlo parameter-uncertainty studies (stub; being built).
