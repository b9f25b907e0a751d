pub mod typical;
