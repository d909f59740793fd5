#pragma once
// Link budget: received power from transmit power, antenna gains and total loss.

namespace skyrelay {

/// Received power, dBm: P_rx = P_tx + G_tx + G_rx - L_total.
/// tx_power_dbm in dBm, gains in dBi, total_loss_db in dB (path loss + obstruction +
/// land cover). InputError if any input is not finite.
double received_power_dbm(double tx_power_dbm, double tx_gain_dbi, double rx_gain_dbi,
                          double total_loss_db);

}  // namespace skyrelay
