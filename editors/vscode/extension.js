// The Charli extension: starts `charli lsp` (configurable) as the language server of .charli files.
const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("charli").get("server.command") || ["charli", "lsp"];
  const server = { command: command[0], args: command.slice(1), transport: TransportKind.stdio };
  client = new LanguageClient("charli", "Charli", server, {
    documentSelector: [{ scheme: "file", language: "charli" }, { scheme: "untitled", language: "charli" }],
  });
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
